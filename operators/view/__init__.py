# SPDX-License-Identifier: GPL-3.0-or-later
"""The n-D View: an object's n-D points projected to what Blender draws, its View modifier attached
and kept in step with the object's rotation, eye and light, and the n-D data kept right through
Join, Edit Mode and Apply. Imports ``data`` and ``nodes``."""
