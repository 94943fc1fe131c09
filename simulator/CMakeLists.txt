# simulator/ is built here once it has sources.
