#Modules, in dependency order(docs / architecture.md) : each may use only those above it.
add_subdirectory(common) add_subdirectory(spline) add_subdirectory(trajectory)
    add_subdirectory(sensor) add_subdirectory(model) add_subdirectory(observability)
        add_subdirectory(objective) add_subdirectory(planning) add_subdirectory(sim)
            add_subdirectory(estimation) add_subdirectory(experiment)
