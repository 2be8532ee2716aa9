rescan_library(rescan_core
  SOURCES assignment.cpp class_table.cpp fs.cpp text.cpp icp_system.cpp log.cpp math.cpp model.cpp motion.cpp nearest_field.cpp point_cloud.cpp
  DEPS Eigen3::Eigen Threads::Threads)
