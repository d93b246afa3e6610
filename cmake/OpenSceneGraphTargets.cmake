# Imported target osgRelief::OpenSceneGraph over FindOpenSceneGraph's variables.
# Used by the build and by the installed package config, so consumers link identically.
if(NOT TARGET osgRelief::OpenSceneGraph)
  add_library(osgRelief::OpenSceneGraph INTERFACE IMPORTED)
  set_target_properties(osgRelief::OpenSceneGraph PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${OPENSCENEGRAPH_INCLUDE_DIRS}"
    INTERFACE_LINK_LIBRARIES "${OPENSCENEGRAPH_LIBRARIES};${OPENTHREADS_LIBRARY}")
endif()
