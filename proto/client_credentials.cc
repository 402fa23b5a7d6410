#include "proto/client_credentials.h"

#include <fstream>
#include <sstream>

namespace dem::v1 {

std::shared_ptr<grpc::ChannelCredentials> ClientCredentials(const std::string& ca_file,
                                                            std::string* error) {
  if (ca_file.empty()) return grpc::InsecureChannelCredentials();
  std::ifstream in(ca_file);
  if (!in) {
    *error = "--tls-ca " + ca_file + ": cannot read";
    return nullptr;
  }
  std::stringstream pem;
  pem << in.rdbuf();
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = pem.str();
  return grpc::SslCredentials(ssl);
}

}  // namespace dem::v1
