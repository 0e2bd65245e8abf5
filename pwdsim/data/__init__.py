"""Profiles from data: session logs (``logs``), logs simulated from a profile (``simulate``),
their counts (``counts``), the order-restricted fit of a profile to them (``fit``, ``hidden``,
``fitted``); uncertain numbers and how settled a recommendation is (``uncertain``,
``recommend``); spreadsheets in and out (``spreadsheet``)."""
