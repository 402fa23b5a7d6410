// Text for XML and HTML: one escaper for the engine's VTK files and demctl's SVG and HTML
// reports (there were two, and only one escaped the apostrophe).
#ifndef DEMSVC_MODEL_XML_H_
#define DEMSVC_MODEL_XML_H_

#include <string>
#include <string_view>

namespace dem {

// `s` safe as XML or HTML text and inside an attribute in either quotes: & < > " ' escaped.
std::string XmlEscape(std::string_view s);

}  // namespace dem

#endif  // DEMSVC_MODEL_XML_H_
