# xmlrpc-c from Debian (libxmlrpc-c++8-dev): the C++ base, registry and Abyss server libraries, and the
# client with its curl transport (the remote rig).
find_library(XMLRPC_SERVER_ABYSS_PP xmlrpc_server_abyss++ REQUIRED)
find_library(XMLRPC_SERVER_PP xmlrpc_server++ REQUIRED)
find_library(XMLRPC_PP xmlrpc++ REQUIRED)
find_library(XMLRPC_SERVER_ABYSS xmlrpc_server_abyss REQUIRED)
find_library(XMLRPC_SERVER xmlrpc_server REQUIRED)
find_library(XMLRPC_ABYSS xmlrpc_abyss REQUIRED)
find_library(XMLRPC xmlrpc REQUIRED)
find_library(XMLRPC_UTIL xmlrpc_util REQUIRED)
find_library(XMLRPC_CLIENT_PP xmlrpc_client++ REQUIRED)
find_library(XMLRPC_CLIENT xmlrpc_client REQUIRED)
find_package(Threads REQUIRED)
dlppf_library(dlppf_server
  SOURCES remote_rig.cc rig_service.cc rigs.cc server.cc service.cc xml_guard.cc xmlrpc_values.cc
  PUBLIC_DEPS dlppf_pipeline dlppf_rig dlppf_core
  PRIVATE_DEPS ${XMLRPC_CLIENT_PP} ${XMLRPC_CLIENT} ${XMLRPC_SERVER_ABYSS_PP} ${XMLRPC_SERVER_PP} ${XMLRPC_PP} ${XMLRPC_SERVER_ABYSS} ${XMLRPC_SERVER}
               ${XMLRPC_ABYSS} ${XMLRPC} ${XMLRPC_UTIL} nlohmann_json::nlohmann_json Threads::Threads)
