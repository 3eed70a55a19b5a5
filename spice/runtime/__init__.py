"""The run loop, its components, and how runs are assembled and executed."""
