"""Shipped scenario files (package data).

paper/ reproduces the paper's figures; examples/ are quick.
"""
