# The Python module `sprawl` (docs/python.md): the C++ extension sprawl._sprawl plus the pure-Python
# layer python/sprawl/__init__.py, laid out in <build>/python/sprawl/ so that
# `PYTHONPATH=<build>/python python3 -c "import sprawl"` works from the build tree.
pybind11_add_module(sprawl_python MODULE sprawl_module.cpp)
target_link_libraries(sprawl_python PRIVATE sprawl_app sprawl_warnings)
set_target_properties(sprawl_python PROPERTIES
  OUTPUT_NAME _sprawl
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python/sprawl")
# Copied at configure time; editing the source file re-runs the configure step on the next build.
configure_file(sprawl/__init__.py "${CMAKE_BINARY_DIR}/python/sprawl/__init__.py" COPYONLY)

# `cmake --install build` puts the package into the interpreter's platlib, the site-packages for
# locally installed packages (/usr/local/lib/python3.11/dist-packages on Debian, not the dpkg-owned
# /usr/lib/python3/dist-packages), unless SPRAWL_PYTHON_INSTALL_DIR says otherwise.
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                OUTPUT_VARIABLE _sprawl_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
set(SPRAWL_PYTHON_INSTALL_DIR "${_sprawl_platlib}" CACHE PATH "where cmake --install puts the sprawl package")
install(TARGETS sprawl_python LIBRARY DESTINATION "${SPRAWL_PYTHON_INSTALL_DIR}/sprawl" COMPONENT python)
install(FILES sprawl/__init__.py DESTINATION "${SPRAWL_PYTHON_INSTALL_DIR}/sprawl" COMPONENT python)
