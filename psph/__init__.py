"""psph: parallel meshfree thermal solver for laser drilling."""
