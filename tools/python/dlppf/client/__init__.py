"""The deep-learning client of the paper's client-server interface (Section 3.3, Steps 1-7)."""
