"""Verification against exact solutions (`lpsph validate --part ...`): one module per case."""
