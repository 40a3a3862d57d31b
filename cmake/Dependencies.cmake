# Every dependency is a Debian 12 package (see tools/setup.sh). Each library asks only for the
# components it links; PCL and OpenCV headers stay in the .cc files that need them.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenEXR REQUIRED)
find_package(nanoflann REQUIRED)
# Debian's PCL config fails looking for MPI unless MPI's C bindings are found first.
find_package(MPI COMPONENTS C)
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features filters registration sample_consensus segmentation)
find_package(OpenMP)
