"""The integrated navigation loop of section 3: the jitted loop with the asynchronous sampling
rule and the fusion of the local filters (loop), latency compensation (latency), runs vmapped as
one loop (vmapped), and one run from its config and streams (runner).
"""
