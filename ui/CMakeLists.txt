# The Qt6 desktop app: QMainWindow with a VTK viewport (Qt6
# QOpenGLWidget driving a vtkGenericOpenGLRenderWindow; Debian's VTK Qt module
# is Qt5-only and is not used), dock panels, and the worker-thread run loop.
if(NOT SANDPILE_BUILD_GUI)
  return()
endif()

find_package(Qt6 REQUIRED COMPONENTS Core Gui Widgets OpenGL OpenGLWidgets Charts)
find_package(VTK 9 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonColor FiltersCore FiltersSources IOXML
  RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation InteractionStyle)

set(CMAKE_AUTOMOC ON)

sandpile_add_library(sandpile_ui
  SOURCES
    scene_document.cpp
    scene_fields.cpp
    grain_data.cpp
    viewport.cpp
    simulation.cpp
    funnel_dock.cpp
    layers_dock.cpp
    materials_dock.cpp
    run_dock.cpp
    energy_dock.cpp
    spectra_dock.cpp
    avalanche_dock.cpp
    replay_dock.cpp
    main_window.cpp
    image_compare.cpp
  DEPS sandpile_solver sandpile_io Qt6::Core Qt6::Gui Qt6::Widgets Qt6::OpenGL Qt6::OpenGLWidgets Qt6::Charts
       ${VTK_LIBRARIES})
set_target_properties(sandpile_ui PROPERTIES AUTOMOC ON)
# VTK headers are third-party: SYSTEM, so our warning flags stay quiet for them.
get_target_property(_sandpile_ui_vtk_includes VTK::CommonCore INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(sandpile_ui SYSTEM PUBLIC ${_sandpile_ui_vtk_includes})
target_compile_definitions(sandpile_ui PUBLIC SANDPILE_GUI_VERSION="${SANDPILE_VERSION_STRING}")
vtk_module_autoinit(TARGETS sandpile_ui MODULES ${VTK_LIBRARIES})

if(TARGET sandpile_gpu)
  target_link_libraries(sandpile_ui PUBLIC sandpile_gpu)
  target_compile_definitions(sandpile_ui PUBLIC SANDPILE_HAVE_GPU=1)
endif()
if(TARGET sandpile_plot)
  target_link_libraries(sandpile_ui PUBLIC sandpile_plot)
  target_compile_definitions(sandpile_ui PUBLIC SANDPILE_HAVE_PLOT=1)
endif()
if(TARGET sandpile_analysis)
  target_link_libraries(sandpile_ui PUBLIC sandpile_analysis)
  target_compile_definitions(sandpile_ui PUBLIC SANDPILE_HAVE_ANALYSIS=1)
endif()

add_executable(sandpile-gui ${PROJECT_SOURCE_DIR}/app/gui_main.cpp)
target_compile_options(sandpile-gui PRIVATE ${SANDPILE_WARNINGS})
target_link_libraries(sandpile-gui PRIVATE sandpile_ui)
set_target_properties(sandpile-gui PROPERTIES AUTOMOC ON)
