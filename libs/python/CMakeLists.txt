# The bridge the Python plugins share (plugins/<kind>/python/): the embedded
# interpreter, the user's class, its arguments and context, Python errors as
# C++ errors. In tree only (not installed): the `python` plugins are mic's own.
add_library(mic_python STATIC bridge.cpp)
add_library(mic::python ALIAS mic_python)
target_include_directories(mic_python PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mic_python PUBLIC mic_interfaces pybind11::embed)
target_compile_options(mic_python PRIVATE ${MIC_WARNINGS})
set_target_properties(mic_python PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)

# What the module `mic` shares with the bridge (mic/python/types.hpp), without the interpreter.
add_library(mic_python_types INTERFACE)
add_library(mic::python_types ALIAS mic_python_types)
target_include_directories(mic_python_types INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mic_python_types INTERFACE mic_interfaces pybind11::headers)
