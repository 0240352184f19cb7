"""Errors that mean "the input is wrong": the CLI turns them into exit status 2 and one line."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: the message names what is wrong and how to fix it."""
