# Zero-phase Butterworth and Parks-McClellan differentiators (issue: recordings and filters).
add_library(vnmpc_filters INTERFACE)
add_library(vnmpc::filters ALIAS vnmpc_filters)
target_link_libraries(vnmpc_filters INTERFACE vnmpc::model)
