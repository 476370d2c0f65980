# SPDX-License-Identifier: GPL-3.0-or-later
"""Geometry Nodes: the node builder that writes Codim's equations into node groups
(``node_builder``, with its field operations ``fields``, ``sockets``, ``drivers``, ``layout`` and
the text dump and hash ``text``), the live Shading group (``shading_nodes``, reading what is lit
through ``shading_reads``), the n-D View group (``view_group``) and its modifier (``view_nodes``),
and the material settings that drive both groups' inputs from the object's custom properties
(``settings``). Imports only ``data``."""
