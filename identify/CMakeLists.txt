# SIVIA with forward-backward contractors and the Ceres least-squares fit.
add_library(vnmpc_identify INTERFACE)
add_library(vnmpc::identify ALIAS vnmpc_identify)
target_link_libraries(vnmpc_identify INTERFACE vnmpc::model vnmpc::filters)
