#include "tofarm/common/yaml.h"

#include <yaml-cpp/depthguard.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "tofarm/common/file_io.h"

namespace tofarm::common {
namespace {

std::string FormatNumber(double v) {
  std::ostringstream ss;
  ss << v;
  return ss.str();
}

std::string DescribeRange(const Range& r) {
  const bool has_min = std::isfinite(r.min);
  const bool has_max = std::isfinite(r.max);
  if (has_min && has_max) {
    return std::string(r.exclusive_min ? "(" : "[") + FormatNumber(r.min) + ", " +
           FormatNumber(r.max) + "]";
  }
  if (has_min) return std::string(r.exclusive_min ? "> " : ">= ") + FormatNumber(r.min);
  if (has_max) return "<= " + FormatNumber(r.max);
  return "any number";
}

}  // namespace

YamlNode::YamlNode(YAML::Node node, std::shared_ptr<State> state, std::string path)
    : node_(std::move(node)), state_(std::move(state)), path_(std::move(path)) {}

namespace {

// Limits of what a configuration file may be: far above any real scene, arm or calibration
// (the default scene has about 150 nodes and depth 5), far below what exhausts memory.
constexpr std::size_t kMaxDocumentBytes = 16u << 20;
constexpr std::size_t kMaxNodes = 200000;
constexpr int kMaxDepth = 64;

// Walks the document as the readers will (aliases expanded), refusing one that expands past
// kMaxNodes (an alias bomb: ten levels of ten aliases are 10^10 nodes), nests deeper than
// kMaxDepth, or repeats a key in a map (YAML forbids it; yaml-cpp keeps the first silently).
void CheckNode(const YAML::Node& node, const std::string& document, const std::string& path, int depth,
               std::size_t& nodes) {
  if (++nodes > kMaxNodes) {
    throw std::invalid_argument(document + ": more than " + std::to_string(kMaxNodes) +
                                " values once aliases are expanded (an alias bomb?); refused");
  }
  if (depth > kMaxDepth) {
    throw std::invalid_argument(document + ": " + (path.empty() ? std::string("the document") : path) +
                                ": nested deeper than " + std::to_string(kMaxDepth) + " levels; refused");
  }
  if (node.IsMap()) {
    std::vector<std::pair<std::string, int>> seen;
    for (const auto& kv : node) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
      const int line = kv.first.Mark().line + 1;
      for (const auto& [k, l] : seen) {
        if (k == key) {
          throw std::invalid_argument(document + ": " + (path.empty() ? key : path + "." + key) +
                                      ": the key is given twice (lines " + std::to_string(l) + " and " +
                                      std::to_string(line) + ")");
        }
      }
      seen.emplace_back(key, line);
      CheckNode(kv.second, document, path.empty() ? key : path + "." + key, depth + 1, nodes);
    }
  } else if (node.IsSequence()) {
    std::size_t i = 0;
    for (const auto& item : node) {
      CheckNode(item, document, path + "[" + std::to_string(i++) + "]", depth + 1, nodes);
    }
  }
}

}  // namespace

void YamlNode::CheckStructure(const YAML::Node& root, const std::string& document_name) {
  std::size_t nodes = 0;
  CheckNode(root, document_name, "", 0, nodes);
}

YamlNode YamlNode::LoadString(const std::string& text, const std::string& document_name) {
  if (text.size() > kMaxDocumentBytes) {
    throw std::invalid_argument(document_name + ": " + std::to_string(text.size()) +
                                " bytes is larger than a configuration file may be (16 MiB)");
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's own guard (2,000 levels) calls this a "bad file" (issue #15, minor).
    throw std::invalid_argument(document_name + ": line " + std::to_string(e.mark.line + 1) +
                                ": nested deeper than " + std::to_string(kMaxDepth) +
                                " levels; refused");
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(document_name + ": YAML syntax error at line " +
                                std::to_string(e.mark.line + 1) + ", column " +
                                std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) {
    throw std::invalid_argument(document_name + ": expected a map of keys at the top level");
  }
  CheckStructure(root, document_name);
  auto state = std::make_shared<State>();
  state->document = document_name;
  return YamlNode(root, state, "");
}

YamlNode YamlNode::LoadFile(const std::filesystem::path& path) {
  return LoadString(ReadFile(path), path.string());
}

const std::string& YamlNode::document() const { return state_->document; }

std::string YamlNode::ChildPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

std::string YamlNode::Where(const std::string& key) const {
  const std::string p = key.empty() ? path_ : ChildPath(key);
  return p.empty() ? state_->document : state_->document + ": " + p;
}

void YamlNode::Fail(const std::string& key, const std::string& message) const {
  throw std::invalid_argument(Where(key) + ": " + message);
}

bool YamlNode::Has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined();
}

bool YamlNode::IsNull(const std::string& key) const { return Has(key) && node_[key].IsNull(); }

std::optional<YAML::Node> YamlNode::Get(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  state_->used.insert(ChildPath(key));
  YAML::Node v = node_[key];
  if (v.IsNull()) return std::nullopt;
  return v;
}

void YamlNode::Ignore(const std::string& key) const {
  if (Has(key)) {
    state_->used.insert(ChildPath(key));
    // Mark the whole subtree.
    std::vector<std::pair<YAML::Node, std::string>> stack{{node_[key], ChildPath(key)}};
    while (!stack.empty()) {
      auto [n, p] = stack.back();
      stack.pop_back();
      state_->used.insert(p);
      if (n.IsMap()) {
        for (const auto& kv : n) stack.emplace_back(kv.second, p + "." + kv.first.as<std::string>());
      } else if (n.IsSequence()) {
        for (std::size_t i = 0; i < n.size(); ++i) {
          stack.emplace_back(n[i], p + "[" + std::to_string(i) + "]");
        }
      }
    }
  }
}

YamlNode YamlNode::Map(const std::string& key) const {
  auto v = Get(key);
  if (!v) return YamlNode(YAML::Node(YAML::NodeType::Map), state_, ChildPath(key));
  if (!v->IsMap()) Fail(key, "expected a map of keys");
  return YamlNode(*v, state_, ChildPath(key));
}

std::vector<YamlNode> YamlNode::List(const std::string& key) const {
  auto v = Get(key);
  std::vector<YamlNode> out;
  if (!v) return out;
  if (!v->IsSequence()) Fail(key, "expected a list");
  for (std::size_t i = 0; i < v->size(); ++i) {
    const std::string p = ChildPath(key) + "[" + std::to_string(i) + "]";
    state_->used.insert(p);
    out.push_back(YamlNode((*v)[i], state_, p));
  }
  return out;
}

double YamlNode::ToNumber(const YAML::Node& value, const std::string& key, Range range) const {
  if (!value.IsScalar()) Fail(key, "expected a number");
  const std::string s = value.Scalar();
  // strtod rather than std::stod: stod throws out_of_range for numbers that underflow to a
  // subnormal or zero (1e-320), which are valid; overflow gives ±inf and is caught below.
  char* end = nullptr;
  errno = 0;
  const double x = s.empty() ? 0.0 : std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || std::isspace(static_cast<unsigned char>(s[0]))) {
    Fail(key, "expected a number, got '" + s + "'");
  }
  if (!std::isfinite(x)) Fail(key, "expected a finite number, got '" + s + "'");
  const bool below = range.exclusive_min ? !(x > range.min) : x < range.min;
  if (below || x > range.max) {
    Fail(key, "value " + s + " is out of range; allowed " + DescribeRange(range));
  }
  return x;
}

double YamlNode::Number(const std::string& key, double default_value, Range range) const {
  auto v = Get(key);
  if (!v) {
    if (IsNull(key)) Fail(key, "expected a number, got null");
    return default_value;
  }
  return ToNumber(*v, key, range);
}

std::optional<double> YamlNode::OptionalNumber(const std::string& key, Range range) const {
  auto v = Get(key);
  if (!v) return std::nullopt;
  return ToNumber(*v, key, range);
}

double YamlNode::RequiredNumber(const std::string& key, Range range) const {
  auto v = Get(key);
  if (!v) Fail(key, "is required (a number)");
  return ToNumber(*v, key, range);
}

int YamlNode::Integer(const std::string& key, int default_value, Range range) const {
  auto v = Get(key);
  if (!v) {
    if (IsNull(key)) Fail(key, "expected a whole number, got null");
    return default_value;
  }
  const double x = ToNumber(*v, key, range);
  if (x != std::floor(x) || std::abs(x) > 2e9) {
    Fail(key, "expected a whole number, got '" + v->Scalar() + "'");
  }
  return static_cast<int>(x);
}

bool YamlNode::Bool(const std::string& key, bool default_value) const {
  auto v = Get(key);
  if (!v) {
    if (IsNull(key)) Fail(key, "expected true or false, got null");
    return default_value;
  }
  if (!v->IsScalar()) Fail(key, "expected true or false");
  const std::string s = v->Scalar();
  if (s == "true" || s == "True" || s == "yes") return true;
  if (s == "false" || s == "False" || s == "no") return false;
  Fail(key, "expected true or false, got '" + s + "'");
}

std::string YamlNode::String(const std::string& key, const std::string& default_value,
                             const std::vector<std::string>& allowed) const {
  auto v = Get(key);
  if (!v) return default_value;
  if (!v->IsScalar()) Fail(key, "expected a string");
  const std::string s = v->Scalar();
  if (!allowed.empty()) {
    bool ok = false;
    std::string list;
    for (const auto& a : allowed) {
      ok = ok || a == s;
      list += (list.empty() ? "" : ", ") + a;
    }
    if (!ok) Fail(key, "unknown value '" + s + "'; allowed: " + list);
  }
  return s;
}

std::string YamlNode::RequiredString(const std::string& key,
                                     const std::vector<std::string>& allowed) const {
  if (!Has(key) || IsNull(key)) Fail(key, "is required (a string)");
  return String(key, "", allowed);
}

std::vector<double> YamlNode::Numbers(const std::string& key,
                                      const std::vector<double>& default_value,
                                      Range range) const {
  auto v = Get(key);
  if (!v) return default_value;
  if (!v->IsSequence()) Fail(key, "expected a list of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < v->size(); ++i) {
    out.push_back(ToNumber((*v)[i], key + "[" + std::to_string(i) + "]", range));
  }
  return out;
}

Vector3 YamlNode::Vector(const std::string& key, const Vector3& default_value, Range range) const {
  if (!Has(key) || IsNull(key)) {
    Get(key);
    return default_value;
  }
  return RequiredVector(key, range);
}

Vector3 YamlNode::RequiredVector(const std::string& key, Range range) const {
  auto v = Get(key);
  if (!v) Fail(key, "is required (a list of 3 numbers)");
  if (!v->IsSequence() || v->size() != 3) Fail(key, "expected a list of 3 numbers");
  Vector3 out;
  for (int i = 0; i < 3; ++i) out[i] = ToNumber((*v)[i], key + "[" + std::to_string(i) + "]", range);
  return out;
}

Matrix3 YamlNode::RequiredMatrix3(const std::string& key) const {
  auto v = Get(key);
  if (!v) Fail(key, "is required (3 rows of 3 numbers)");
  if (!v->IsSequence() || v->size() != 3) Fail(key, "expected 3 rows of 3 numbers");
  Matrix3 m;
  for (int r = 0; r < 3; ++r) {
    const YAML::Node row = (*v)[r];
    if (!row.IsSequence() || row.size() != 3) Fail(key, "expected 3 rows of 3 numbers");
    for (int c = 0; c < 3; ++c) {
      m(r, c) = ToNumber(row[c], key + "[" + std::to_string(r) + "][" + std::to_string(c) + "]", {});
    }
  }
  return m;
}

void YamlNode::CheckUsed(const YAML::Node& node, const std::string& path) const {
  if (node.IsMap()) {
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      const std::string p = path.empty() ? key : path + "." + key;
      if (!state_->used.count(p)) {
        throw std::invalid_argument(state_->document + ": " + p + ": unknown key");
      }
      CheckUsed(kv.second, p);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      CheckUsed(node[i], path + "[" + std::to_string(i) + "]");
    }
  }
}

void YamlNode::CheckAllKeysUsed() const { CheckUsed(node_, path_); }

void EmitTransform(YAML::Emitter& out, const RigidTransform& X) {
  out << YAML::BeginMap << YAML::Key << "rotation" << YAML::Value << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int c = 0; c < 3; ++c) out << X.linear()(r, c);
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq << YAML::Key << "translation_mm" << YAML::Value << YAML::Flow
      << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) out << X.translation()[i] * 1e3;
  out << YAML::EndSeq << YAML::EndMap;
}

RigidTransform ReadTransform(const YamlNode& node) {
  const Matrix3 R = node.RequiredMatrix3("rotation");
  if (!(R.transpose() * R).isApprox(Matrix3::Identity(), 1e-6) || R.determinant() < 0.0) {
    node.Fail("rotation", "is not a rotation matrix (orthonormal, determinant +1)");
  }
  const Vector3 t_mm = node.RequiredVector("translation_mm");
  return MakeTransform(R, t_mm * 1e-3);
}

}  // namespace tofarm::common
