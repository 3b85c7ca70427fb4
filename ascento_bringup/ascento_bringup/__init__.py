"""Bring-up of the Ascento stack: a process supervisor, the sim/robot stacks and the full demo."""
