"""The live system (camera source -> perception -> policy -> robot backend).

So far: :mod:`.cameras`, the camera sources behind one interface (``CameraSource``) and their
registry (``CAMERAS``). The live engine itself is built on the turn kernel. Nothing heavy is
imported here: OpenCV is imported by the sources that need it, when they are opened.
"""
