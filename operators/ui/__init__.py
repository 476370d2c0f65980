# SPDX-License-Identifier: GPL-3.0-or-later
"""The interface: the settings (``Object.codim``, ``Scene.codim``), the sidebar panel and the Add
menu's operators (tori, wound curves, formula manifolds, fur)."""
