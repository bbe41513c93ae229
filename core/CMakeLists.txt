# Qt-free core modules, in dependency order. Each is one target, decant::<module>.
add_subdirectory(base)
add_subdirectory(geometry)
