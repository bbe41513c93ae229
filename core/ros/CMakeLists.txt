# The ROS1 backends: Baxter (robot) and the rig's image topics (frames), plus rosbag import. The
# only module that includes roscpp; it is built when roscpp is found (DECANT_WITH_ROS).
find_package(roscpp REQUIRED)
find_package(rosbag REQUIRED)
find_package(message_filters REQUIRED)
find_package(roslz4 REQUIRED)
find_package(BZip2 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)

# Baxter's messages, generated from the .msg texts in msg/ with Debian's gencpp (DESIGN.md, traps).
set(DECANT_GENCPP /usr/lib/gencpp/gen_cpp.py)
set(DECANT_ROS_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(baxter_headers)
foreach(msg JointCommand AssemblyState)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/msg/baxter_core_msgs/${msg}.msg)
  set(out ${DECANT_ROS_GEN}/baxter_core_msgs/${msg}.h)
  add_custom_command(
    OUTPUT ${out}
    COMMAND /usr/bin/python3 ${DECANT_GENCPP} ${src} -p baxter_core_msgs
            -o ${DECANT_ROS_GEN}/baxter_core_msgs -e /usr/share/gencpp
            -I baxter_core_msgs:${CMAKE_CURRENT_SOURCE_DIR}/msg/baxter_core_msgs
    DEPENDS ${src}
    COMMENT "gencpp baxter_core_msgs/${msg}"
    VERBATIM)
  list(APPEND baxter_headers ${out})
endforeach()
add_custom_target(decant_baxter_msgs DEPENDS ${baxter_headers})

decant_module(ros src/ros_support.cpp src/rig_publisher.cpp src/baxter_robot.cpp src/ros_frame_source.cpp src/bag_import.cpp src/bag_check.cpp)
add_dependencies(decant_ros decant_baxter_msgs)
target_include_directories(decant_ros PRIVATE ${roslz4_INCLUDE_DIRS})
target_include_directories(decant_ros PUBLIC ${DECANT_ROS_GEN} ${roscpp_INCLUDE_DIRS}
                                             ${rosbag_INCLUDE_DIRS} ${message_filters_INCLUDE_DIRS})
target_link_libraries(decant_ros
  PUBLIC decant::robot decant::sensors decant::dataset ${roscpp_LIBRARIES} ${rosbag_LIBRARIES}
         ${message_filters_LIBRARIES} opencv_core
  PRIVATE opencv_imgproc Threads::Threads ${roslz4_LIBRARIES} BZip2::BZip2)
# ROS1's generated message headers use std::allocator<void>::rebind, which C++20 removed: this
# module is C++17, and its public headers include no ROS header, so everything else stays C++20.
set_target_properties(decant_ros PROPERTIES CXX_STANDARD 17)
