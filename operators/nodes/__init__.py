# SPDX-License-Identifier: GPL-3.0-or-later
"""Geometry Nodes: the builder that writes Codim's equations into node groups (and its drivers, layout
and text dump), the live Shading group, the n-D View group, and the material settings that drive
both groups' inputs from the object's custom properties. Imports only ``data``."""
