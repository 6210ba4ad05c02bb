"""The click command-line front end of lpsph (thin: parse, call lpsph, print)."""
