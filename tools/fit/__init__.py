"""Doc writers of docs/fitting.md: the fit campaign's table and the walkthrough."""
