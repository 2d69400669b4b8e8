"""Drawing of body states to RGB arrays, with no display and no physics.

``canvas.Canvas`` maps world coordinates (body lengths) to pixels and draws with Pillow;
``worm`` and ``sheet`` draw one body each.
"""
