"""Shared pytest set-up: deterministic property tests on CI, so a landing never hinges on a lucky draw."""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")
