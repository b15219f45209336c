# Validated NMPC (branch and prune over input intervals, interval cost).
add_library(vnmpc_nmpc INTERFACE)
add_library(vnmpc::nmpc ALIAS vnmpc_nmpc)
target_link_libraries(vnmpc_nmpc INTERFACE vnmpc::model)
