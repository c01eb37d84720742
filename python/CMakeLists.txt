# The Python module `mic`: the package python/mic/ (pure Python) around the
# extension mic._mic (these sources, pybind11). Importable from the build tree
# (PYTHONPATH=build/python) and installed by `cmake --install` into
# <prefix>/lib/python3/dist-packages/mic.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
pybind11_add_module(mic_python_module NO_EXTRAS ${sources})  # NO_EXTRAS: no LTO (slow links)
target_link_libraries(mic_python_module PRIVATE mic_core mic::python_types)
target_include_directories(mic_python_module PRIVATE ${PROJECT_SOURCE_DIR}/core)
target_compile_options(mic_python_module PRIVATE ${MIC_WARNINGS})
set_target_properties(mic_python_module PROPERTIES OUTPUT_NAME _mic
                      LIBRARY_OUTPUT_DIRECTORY ${MIC_PYTHON_OUTPUT_DIR}/mic)

file(GLOB package_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mic/*.py)
foreach(f ${package_files})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${MIC_PYTHON_OUTPUT_DIR}/mic/${name} COPYONLY)
endforeach()

# MatterSim: MatterSim's Python API over core/world/mattersim.hpp, a top-level
# module beside the package (import MatterSim), built with mic's.
pybind11_add_module(mattersim_python_module NO_EXTRAS ${CMAKE_CURRENT_SOURCE_DIR}/mattersim/module.cpp)
target_link_libraries(mattersim_python_module PRIVATE mic_world)
target_compile_options(mattersim_python_module PRIVATE ${MIC_WARNINGS})
set_target_properties(mattersim_python_module PROPERTIES OUTPUT_NAME MatterSim
                      LIBRARY_OUTPUT_DIRECTORY ${MIC_PYTHON_OUTPUT_DIR})
add_dependencies(mic_python_module mattersim_python_module)

install(TARGETS mic_python_module LIBRARY DESTINATION ${MIC_PYTHON_INSTALL_DIR}/mic)
install(TARGETS mattersim_python_module LIBRARY DESTINATION ${MIC_PYTHON_INSTALL_DIR})
install(FILES ${package_files} DESTINATION ${MIC_PYTHON_INSTALL_DIR}/mic)
