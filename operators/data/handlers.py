# SPDX-License-Identifier: GPL-3.0-or-later
"""Adding and removing Codim's ``bpy.app.handlers`` callbacks, the same way in every module.

A module lists its handlers as (handler list, callback) pairs, e.g.
``((bpy.app.handlers.load_post, _on_load),)``; :func:`attach` adds each callback once, and
:func:`detach` removes every copy in reverse order, so enabling, disabling and enabling the
extension again never leaves a callback behind or twice.
"""


def attach(pairs):
    for handlers, handler in pairs:
        if handler not in handlers:
            handlers.append(handler)


def detach(pairs):
    for handlers, handler in reversed(pairs):
        while handler in handlers:
            handlers.remove(handler)
