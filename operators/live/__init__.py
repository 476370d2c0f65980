# SPDX-License-Identifier: GPL-3.0-or-later
"""Live shading: the Shading modifier started, kept in sync and stopped, so Blender's evaluator
lights the object on every update. Never imports ``bake`` (the two share ``data``, ``nodes`` and
``view``)."""
