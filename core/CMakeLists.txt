# Qt-free core modules, in dependency order. Each is one target, decant::<module>.
add_subdirectory(base)
add_subdirectory(geometry)
add_subdirectory(raycast)
add_subdirectory(sensors)
add_subdirectory(dataset)
add_subdirectory(calibration)
add_subdirectory(perception)
add_subdirectory(sim)
