"""Stability: equilibria and margins (`equilibrium`), the report (`report`), the twin's
sampled loop (`sampled`), the solve report (`solve_report`)."""
