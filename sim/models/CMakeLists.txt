# Robot and scene assets. Target jolt_assets fills ${CMAKE_BINARY_DIR}/assets/ with
#   panda.urdf, panda_robot.xml (generated from panda.urdf), panda_scene.xml,
#   panda_hitting_scene.xml, mobile_dual_arm.urdf, textures/ (tag36h11 box faces + tags.yaml).
# Anything loading the scene depends on jolt_assets and reads ${JOLT_ASSETS_DIR}.
pkg_check_modules(JOLT_ASSETS_URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(JOLT_ASSETS_APRILTAG REQUIRED IMPORTED_TARGET apriltag)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)

set(JOLT_ASSETS_DIR ${CMAKE_BINARY_DIR}/assets CACHE INTERNAL "Built robot/scene assets")
set(JOLT_BOX_SIDE 0.12)
# Simulation-only joint dynamics (the controller's URDF model has none: deliberate mismatch).
set(JOLT_PANDA_DAMPING 0.2)
set(JOLT_PANDA_FRICTIONLOSS 0.1)

add_executable(jolt_urdf_to_mjcf tools/urdf_to_mjcf.cc)
target_link_libraries(jolt_urdf_to_mjcf PRIVATE PkgConfig::JOLT_ASSETS_URDFDOM Eigen3::Eigen jolt::cli)

add_executable(jolt_make_tag_textures tools/make_tag_textures.cc)
# image_u8_destroy lives in libapriltag-utils, which apriltag.pc does not list.
find_library(JOLT_APRILTAG_UTILS_LIBRARY apriltag-utils REQUIRED)
target_link_libraries(jolt_make_tag_textures PRIVATE jolt::cli PkgConfig::JOLT_ASSETS_APRILTAG
                                                     ${JOLT_APRILTAG_UTILS_LIBRARY} ${OpenCV_LIBS})
target_include_directories(jolt_make_tag_textures PRIVATE ${OpenCV_INCLUDE_DIRS})

set(source_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(copied_files
    ${JOLT_ASSETS_DIR}/panda.urdf ${JOLT_ASSETS_DIR}/mobile_dual_arm.urdf
    ${JOLT_ASSETS_DIR}/panda_scene.xml ${JOLT_ASSETS_DIR}/panda_hitting_scene.xml)
add_custom_command(
  OUTPUT ${copied_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${JOLT_ASSETS_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source_dir}/urdf/panda.urdf
          ${source_dir}/urdf/mobile_dual_arm.urdf ${source_dir}/scene/panda_scene.xml
          ${source_dir}/scene/panda_hitting_scene.xml ${JOLT_ASSETS_DIR}/
  DEPENDS ${source_dir}/urdf/panda.urdf ${source_dir}/urdf/mobile_dual_arm.urdf
          ${source_dir}/scene/panda_scene.xml ${source_dir}/scene/panda_hitting_scene.xml
  COMMENT "Copying robot and scene assets")

add_custom_command(
  OUTPUT ${JOLT_ASSETS_DIR}/panda_robot.xml
  COMMAND ${CMAKE_COMMAND} -E make_directory ${JOLT_ASSETS_DIR}
  COMMAND jolt_urdf_to_mjcf --urdf ${source_dir}/urdf/panda.urdf --out
          ${JOLT_ASSETS_DIR}/panda_robot.xml --damping ${JOLT_PANDA_DAMPING} --frictionloss
          ${JOLT_PANDA_FRICTIONLOSS} --motors --site panda_contact:ee_contact
          --geom-class impact_pad:impact
  DEPENDS jolt_urdf_to_mjcf ${source_dir}/urdf/panda.urdf
  COMMENT "Generating panda_robot.xml from panda.urdf")

set(texture_files tag_px.png tag_nx.png tag_py.png tag_ny.png tag_pz.png tag_nz.png tags.yaml)
list(TRANSFORM texture_files PREPEND ${JOLT_ASSETS_DIR}/textures/)
add_custom_command(
  OUTPUT ${texture_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${JOLT_ASSETS_DIR}/textures
  COMMAND jolt_make_tag_textures ${JOLT_ASSETS_DIR}/textures ${JOLT_BOX_SIDE}
  DEPENDS jolt_make_tag_textures
  COMMENT "Rendering tag36h11 box textures")

add_custom_target(jolt_assets ALL DEPENDS ${copied_files} ${JOLT_ASSETS_DIR}/panda_robot.xml
                                          ${texture_files})
