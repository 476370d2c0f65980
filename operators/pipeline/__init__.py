# SPDX-License-Identifier: GPL-3.0-or-later
"""What pipelines call: the command line (``blender -c codim ...``) and the export hooks."""
