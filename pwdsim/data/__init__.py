"""Profiles from data: uncertain numbers, how settled a recommendation is, spreadsheets."""
