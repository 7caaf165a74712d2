#pragma once
// Strict well-formedness check of the report (libxml2's XML parser, no recovery, no network)
// and XPath look-ups into it, for the report tests.
#include <libxml/parser.h>
#include <libxml/xpath.h>
#include <libxml/xpathInternals.h>

#include <string>
#include <vector>

namespace spancal::testing {

inline const xmlChar* xc(const char* s) { return reinterpret_cast<const xmlChar*>(s); }

class XmlDoc {
 public:
  // Parses `text`; error() is empty when it is well-formed XML.
  explicit XmlDoc(const std::string& text) {
    doc_ = xmlReadMemory(text.data(), static_cast<int>(text.size()), "report.html", "UTF-8",
                         XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING);
    if (!doc_) {
      const xmlError* e = xmlGetLastError();
      error_ = e && e->message ? std::string(e->message) + " at line " + std::to_string(e->line)
                               : "not well-formed";
    }
  }
  ~XmlDoc() {
    if (doc_) xmlFreeDoc(doc_);
  }
  XmlDoc(const XmlDoc&) = delete;
  XmlDoc& operator=(const XmlDoc&) = delete;
  const std::string& error() const { return error_; }
  bool ok() const { return doc_ != nullptr; }

  // String values of the nodes an XPath expression selects (prefixes h: XHTML, s: SVG).
  std::vector<std::string> strings(const std::string& xpath) const {
    std::vector<std::string> out;
    if (!doc_) return out;
    xmlXPathContextPtr ctx = xmlXPathNewContext(doc_);
    xmlXPathRegisterNs(ctx, xc("h"), xc("http://www.w3.org/1999/xhtml"));
    xmlXPathRegisterNs(ctx, xc("s"), xc("http://www.w3.org/2000/svg"));
    xmlXPathObjectPtr r = xmlXPathEvalExpression(xc(xpath.c_str()), ctx);
    if (r && r->nodesetval)
      for (int i = 0; i < r->nodesetval->nodeNr; ++i) {
        xmlChar* s = xmlNodeGetContent(r->nodesetval->nodeTab[i]);
        out.emplace_back(s ? reinterpret_cast<const char*>(s) : "");
        xmlFree(s);
      }
    if (r) xmlXPathFreeObject(r);
    xmlXPathFreeContext(ctx);
    return out;
  }
  double number(const std::string& xpath) const {
    xmlXPathContextPtr ctx = xmlXPathNewContext(doc_);
    xmlXPathRegisterNs(ctx, xc("h"), xc("http://www.w3.org/1999/xhtml"));
    xmlXPathRegisterNs(ctx, xc("s"), xc("http://www.w3.org/2000/svg"));
    xmlXPathObjectPtr r = xmlXPathEvalExpression(xc(xpath.c_str()), ctx);
    const double v = r ? xmlXPathCastToNumber(r) : -1;
    if (r) xmlXPathFreeObject(r);
    xmlXPathFreeContext(ctx);
    return v;
  }
  // The text of the element with data-key = key ("" when absent).
  std::string key(const std::string& k) const {
    const auto v = strings("//*[@data-key='" + k + "']");
    return v.empty() ? std::string() : v.front();
  }

 private:
  xmlDocPtr doc_ = nullptr;
  std::string error_;
};

}  // namespace spancal::testing
