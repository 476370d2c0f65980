"""Codim's engine: the illumination model of Banks, "Illumination in Diverse Codimensions"
(SIGGRAPH 1994), for any k-manifold in n-space, in plain numpy.

Nothing here imports bpy or mathutils (a test enforces it), so the engine can be tested, profiled
and scripted without Blender. Modules import each other relatively, because inside Blender this
package loads as ``bl_ext.<repository>.codim.codim_addon``. Equation numbers in docstrings refer to
the project's MODEL.md.
"""
