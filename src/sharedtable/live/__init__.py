"""The live system (camera source -> perception -> policy -> robot backend).

So far the camera sources: :mod:`.cameras` (the ``CameraSource`` interface, options, the
``CAMERAS`` registry and ``open_camera``), :mod:`.synthetic_camera` and :mod:`.capture`. The
live engine itself is built on the turn kernel. Nothing heavy is imported here: OpenCV is
imported by the sources that need it, when they are opened.
"""
