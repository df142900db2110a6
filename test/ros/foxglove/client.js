// Foxglove's own WebSocket client against the sim's live view (test/ros/test_live_view.py).
// node client.js URL ODOM_TOPIC WRENCH_TOPIC WRENCH_SCHEMA_FILE: prints one JSON object per line
// ({"odom": ...}, {"description": ...}, {"tf": ...}, {"parameters": ...}, {"published": n}).
const fs = require("fs");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader, MessageWriter } = require("@foxglove/rosmsg2-serialization");

const [url, odomTopic, wrenchTopic, wrenchSchemaFile] = process.argv.slice(2);
const SUBPROTOCOL = "foxglove.sdk.v1";   // what the SDK's server speaks
const print = (obj) => process.stdout.write(JSON.stringify(obj) + "\n");
// Ending by closing everything (not process.exit) lets the piped stdout drain first.
let deadline;
const finish = (code) => { process.exitCode = code; clearTimeout(deadline); client.close(); };
const fail = (error) => { print({ error }); finish(1); };
const ws = new WebSocket(url, [SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const readers = new Map();   // subscription id -> {topic, reader}
let odomCount = 0;
let published = 0;
const PARAM = "excitation.x.amplitude";

client.on("error", (e) => fail(String(e)));
client.on("advertise", (channels) => {
  for (const ch of channels) {
    if (![odomTopic, "/tf", odomTopic.replace(/odom$/, "robot_description")].includes(ch.topic)) continue;
    if (ch.encoding !== "cdr" || ch.schemaEncoding !== "ros2msg") { fail(`channel ${ch.topic}: ${ch.encoding}/${ch.schemaEncoding}`); return; }
    const reader = new MessageReader(parse(ch.schema, { ros2: true }));
    readers.set(client.subscribe(ch.id), { topic: ch.topic, reader });
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const { topic, reader } = readers.get(subscriptionId);
  const msg = reader.readMessage(data);
  const bytes = Buffer.from(data.buffer, data.byteOffset, data.byteLength).toString("base64");
  if (topic === odomTopic) {
    odomCount += 1;
    if (odomCount <= 50) print({ odom: { sec: msg.header.stamp.sec, nanosec: msg.header.stamp.nanosec, x: msg.pose.pose.position.x, log_time: Number(timestamp), cdr: bytes } });
    if (odomCount === 50) client.getParameters([PARAM], "get");
  } else if (topic === "/tf") {
    if (!readers.seenTf) print({ tf: msg.transforms.map((t) => t.child_frame_id) });
    readers.seenTf = true;
  } else if (!readers.seenDescription) {
    readers.seenDescription = true;
    print({ description: msg.data.slice(0, 200) });
  }
});
client.on("parameterValues", ({ parameters, id }) => {
  print({ parameters, id });
  if (id === "get") client.setParameters([{ name: PARAM, value: 0.0 }], "set");
  else if (id === "set") startPublishing();
});
function startPublishing() {
  const schema = fs.readFileSync(wrenchSchemaFile, "utf8");
  const writer = new MessageWriter(parse(schema, { ros2: true }));
  const channel = client.advertise({ topic: wrenchTopic, encoding: "cdr", schemaName: "geometry_msgs/msg/WrenchStamped", schema, schemaEncoding: "ros2msg" });
  const timer = setInterval(() => {
    const msg = { header: { stamp: { sec: 0, nanosec: 0 }, frame_id: "base_link" }, wrench: { force: { x: 50.0, y: 0.0, z: 0.0 }, torque: { x: 0.0, y: 0.0, z: 0.0 } } };
    client.sendMessage(channel, writer.writeMessage(msg));
    published += 1;
    if (published === 50) { clearInterval(timer); print({ published }); setTimeout(() => finish(0), 500); }
  }, 20);
}
deadline = setTimeout(() => fail("timed out"), 60000);
