# SPDX-License-Identifier: GPL-3.0-or-later
"""The n-D View: which objects it draws and the view each is seen through (``nd_objects``), the
frames they are lit with (``lighting_frames``), their n-D points and frames projected to what
Blender draws, the bake's reference (``view_projection``), the View modifier attached and kept in
step with the object's rotation, eye and light (``view_attach``), and the n-D data kept right
through Join (``joins``), Edit Mode (``edit_moves``) and Apply, by the handlers
(``view_handlers``). Imports ``data`` and ``nodes``."""
