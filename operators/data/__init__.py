# SPDX-License-Identifier: GPL-3.0-or-later
"""What Codim keeps in Blender's data and the facts every other package reads: the saved keys and
attributes (``ndstore``), what a Codim object is (``objects``), Codim's own modifiers and groups
recognised (``codim_modifiers``), the modifier inputs, display materials, the scene's lights and
camera, quality notes, what an object is lit as (``subject``), the colours Live keeps in the data
(``shown``) and the handler plumbing. It imports no other package of ``operators``."""
