# SPDX-License-Identifier: GPL-3.0-or-later
"""The bake: gather what an object is lit with, shade it with the numpy engine, write the colours
into the data; what a bake refuses, its cache, Auto Re-Bake on frame changes, and what a Blender
without Codim renders right. Never imports ``live``."""
