type: heightmap
file: height.png
texel_size: 0.5
