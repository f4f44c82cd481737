# Modules, in dependency order (DESIGN.md §2): each may use only those above it.
add_subdirectory(common)
add_subdirectory(spline)
add_subdirectory(trajectory)
add_subdirectory(model)
add_subdirectory(observability)
add_subdirectory(planning)
add_subdirectory(sensor)
add_subdirectory(config)
