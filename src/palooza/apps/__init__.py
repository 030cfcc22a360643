"""Front-ends: the command line (:mod:`.cli`), the browser viewer (:mod:`.viewer`) and
the demo (:mod:`.demo`); the Blender add-on and the batch runner live here too.

Each turns its application's objects (options, a browser's requests, a Blender scene)
into arrays or an open stage and calls the same core and jobs; no solver logic lives
in a front-end, and nothing below imports one.
"""
