"""Data: session logs (``logs``), logs simulated from a profile (``simulate``), their counts
(``counts``) and the order-restricted fit of a profile to them (``fit``)."""
