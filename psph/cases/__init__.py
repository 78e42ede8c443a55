"""Built-in cases: each turns a validated scene into a run and a result."""
