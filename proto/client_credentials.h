// Channel credentials for clients of the API (demctl, dem-worker): plaintext, or TLS trusting
// the PEM roots in a file. Shared so both speak TLS the same way.
#ifndef DEMSVC_PROTO_CLIENT_CREDENTIALS_H_
#define DEMSVC_PROTO_CLIENT_CREDENTIALS_H_

#include <grpcpp/security/credentials.h>

#include <memory>
#include <string>

namespace dem::v1 {

// `ca_file` empty: plaintext. Otherwise TLS with its roots; nullptr and *error set when the
// file cannot be read.
std::shared_ptr<grpc::ChannelCredentials> ClientCredentials(const std::string& ca_file,
                                                            std::string* error);

}  // namespace dem::v1

#endif  // DEMSVC_PROTO_CLIENT_CREDENTIALS_H_
