# SPDX-License-Identifier: GPL-3.0-or-later
"""Live shading: the Shading modifier started, kept in sync and stopped (``live_switch``), so
Blender's evaluator lights the object on every update; its inputs and the tangents kept for it
(``live_inputs``), its place last in the stack (``live_stack``), the scene's group it shares
(``live_group``), what the panel says about it (``live_problems``) and the handlers
(``live_handlers``). Never imports ``bake`` (the two share ``data``, ``nodes`` and ``view``)."""
