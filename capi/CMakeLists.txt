# liblipmotion: the C interface (include/lipmotion/lipmotion.h), a shared library over the stage
# libraries. Only the header's lipmotion_* functions are exported (lipmotion.map); the stages,
# the C++ runtime's templates and everything else stay inside.
add_library(lipmotion_capi SHARED lipmotion.cpp session.cpp)
target_include_directories(lipmotion_capi
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR})
set(LIPMOTION_CAPI_STAGES core media audio phonetics track align face export dynamics synth)
foreach(stage IN LISTS LIPMOTION_CAPI_STAGES)
  # Code linked into a shared library must be position-independent.
  set_target_properties(lipmotion_${stage} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(lipmotion_capi PRIVATE lipmotion_${stage})
endforeach()
target_link_libraries(lipmotion_capi PRIVATE fmt::fmt ${CMAKE_DL_LIBS})
# dlib: the face stage links its static archive, which is not position-independent; a shared
# library (this one) takes dlib's shared library in its place, the programs keep the archive.
pkg_check_modules(LIPMOTION_CAPI_DLIB REQUIRED dlib-1)
find_library(LIPMOTION_CAPI_DLIB_SHARED NAMES libdlib.so HINTS ${LIPMOTION_CAPI_DLIB_LIBRARY_DIRS} REQUIRED)
if(DLIB_STATIC_LIBRARY)
  get_target_property(face_links lipmotion_face INTERFACE_LINK_LIBRARIES)
  string(REPLACE "${DLIB_STATIC_LIBRARY}"
         "$<IF:$<STREQUAL:$<TARGET_PROPERTY:TYPE>,SHARED_LIBRARY>,${LIPMOTION_CAPI_DLIB_SHARED},${DLIB_STATIC_LIBRARY}>"
         face_links "${face_links}")
  set_target_properties(lipmotion_face PROPERTIES INTERFACE_LINK_LIBRARIES "${face_links}")
endif()
# The installed default speaker, from the installed library's own folder.
file(RELATIVE_PATH LIPMOTION_LIBDIR_TO_DATADIR ${CMAKE_INSTALL_FULL_LIBDIR} ${CMAKE_INSTALL_FULL_DATADIR})
target_compile_definitions(lipmotion_capi PRIVATE
  LIPMOTION_VERSION="${PROJECT_VERSION}" LIPMOTION_LIBDIR_TO_DATADIR="${LIPMOTION_LIBDIR_TO_DATADIR}")
set_target_properties(lipmotion_capi PROPERTIES
  OUTPUT_NAME lipmotion
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  C_VISIBILITY_PRESET hidden
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lipmotion.map)
target_link_options(lipmotion_capi PRIVATE
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/lipmotion.map -Wl,--no-undefined -Wl,--as-needed)

file(RELATIVE_PATH LIPMOTION_PKGCONFIG_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
configure_file(lipmotion.pc.in ${PROJECT_BINARY_DIR}/lipmotion.pc @ONLY)
install(TARGETS lipmotion_capi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${PROJECT_SOURCE_DIR}/include/lipmotion/lipmotion.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lipmotion)
install(FILES ${PROJECT_BINARY_DIR}/lipmotion.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(FILES ${PROJECT_SOURCE_DIR}/examples/text_to_blendshapes.c ${PROJECT_SOURCE_DIR}/examples/pcm_to_frames.c
  DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
