"""The renderer: scene → rasterize (VTK draws triangle ids) → reconstruct → shade (the core) → frame.

``meshes`` builds triangle meshes, ``raster`` the visibility buffer, ``rays`` and
``reconstruct`` (compiled loops in ``kernels``, split into ``bands``) the exact surface per pixel,
``samples`` the points a shading frequency lights, ``render`` puts it together into a ``frame``;
``reference`` renders the analytic surfaces and ``compare`` measures errors.  It imports the core
and ``explorer.io``.
"""
