# Generators of the examples' part meshes (the meshes are not committed).
add_executable(make_table_meshes table/make_table_meshes.cpp)
