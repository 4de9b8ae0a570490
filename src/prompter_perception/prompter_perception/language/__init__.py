"""Instruction parsing learned from ALFRED: data, network, parser, training and evaluation."""
