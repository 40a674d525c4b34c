# Google Benchmark programs and accuracy studies. Each prints its figures and their ratio
# to a baseline measured in the same run. OpenCV and orocos KDL are used only here.
find_package(benchmark REQUIRED)
