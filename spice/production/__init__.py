"""Products, tasks and the state machines of workstations and carriers."""
