"""The fleet: what moves the carriers and who switches them on.

`simulator.Simulator` is the simulated plant (the diff-drive PolyBots on the
floor); `operator.Operator` is the test operator of report 5.1.1, who
switches carriers on, injects the scheduled faults and, in FPSP runs, lifts
stuck carriers clear.
"""
