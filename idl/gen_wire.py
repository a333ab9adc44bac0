#!/usr/bin/env python3
"""Generates SceneBot's vendor-neutral message structs and their glue to both DDS vendors.

fastddsgen (C++ classes) and idlc (C structs) each generate their own types from the IDL; this script
reads the same IDL and writes, per IDL file:
  <out>/include/scenebot/msg/<stem>.hpp      plain C++ structs (std::array, std::vector, std::string)
  <out>/src/<stem>_fastdds.cpp               conversion to/from fastddsgen's classes
  <out>/src/<stem>_cyclonedds.cpp            conversion to/from idlc's C structs
  <out>/src/<stem>_type_ops.cpp              the type-erased TypeOps table the transport uses
  <out>/include/scenebot/msg/<stem>_fill.hpp deterministic sample filling, for tests
and one <out>/include/scenebot/msg/all_types.hpp listing every struct.

Only the IDL subset the project uses is accepted (modules, consts, structs with primitive, string,
struct, 1-D array and unbounded sequence members); anything else is an error naming file and line.
"""
import pathlib
import re
import sys

PRIMITIVES = {
    "octet": "uint8_t", "boolean": "bool", "char": "char",
    "short": "int16_t", "unsigned short": "uint16_t",
    "long": "int32_t", "unsigned long": "uint32_t",
    "long long": "int64_t", "unsigned long long": "uint64_t",
    "float": "float", "double": "double",
    "int8": "int8_t", "uint8": "uint8_t", "int16": "int16_t", "uint16": "uint16_t",
    "int32": "int32_t", "uint32": "uint32_t", "int64": "int64_t", "uint64": "uint64_t",
}


class IdlError(Exception):
    pass


class Field:
    def __init__(self, type_name, name, array, sequence):
        self.type_name = type_name  # primitive IDL name, "string", or a Struct
        self.name = name
        self.array = array  # int or None
        self.sequence = sequence  # bool

    @property
    def is_struct(self):
        return isinstance(self.type_name, Struct)


class Struct:
    def __init__(self, modules, name, idl_file):
        self.modules = modules  # ["scenebot", "msg", "dds_"]
        self.name = name  # "RootState_"
        self.idl_file = idl_file
        self.fields = []

    @property
    def dds_name(self):
        return "::".join(self.modules + [self.name])

    @property
    def neutral_ns(self):
        return "::".join(m for m in self.modules if m != "dds_")

    @property
    def neutral_name(self):
        return self.name[:-1] if self.name.endswith("_") else self.name

    @property
    def neutral(self):
        return "::" + self.neutral_ns + "::" + self.neutral_name

    @property
    def fast(self):
        return "::" + self.dds_name

    @property
    def c_name(self):
        return "_".join(self.modules + [self.name])

    @property
    def c_ref(self):
        return "::" + self.c_name

    @property
    def mangled(self):
        return self.c_name


def tokenize(text, path):
    """Yields (token, line) with comments and preprocessor lines removed."""
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.split("//", 1)[0]
        if line.strip().startswith("#"):
            raise IdlError(f"{path}:{lineno}: preprocessor directives are not supported")
        for tok in re.findall(r"@?[A-Za-z_][A-Za-z_0-9]*|\d+|::|[{}<>;\[\],=]", line):
            yield tok, lineno
        rest = re.sub(r"@?[A-Za-z_][A-Za-z_0-9]*|\d+|::|[{}<>;\[\],=]|\s", "", line)
        if rest:
            raise IdlError(f"{path}:{lineno}: unexpected characters {rest!r}")


class Parser:
    def __init__(self, path, known_structs):
        self.path = path
        self.toks = list(tokenize(path.read_text(), path))
        self.i = 0
        self.consts = {}
        self.structs = []
        self.known = known_structs  # dds_name -> Struct, across files

    def peek(self):
        return self.toks[self.i][0] if self.i < len(self.toks) else None

    def line(self):
        return self.toks[min(self.i, len(self.toks) - 1)][1] if self.toks else 0

    def fail(self, msg):
        raise IdlError(f"{self.path}:{self.line()}: {msg}")

    def take(self, expected=None):
        if self.i >= len(self.toks):
            self.fail("unexpected end of file")
        tok = self.toks[self.i][0]
        if expected is not None and tok != expected:
            self.fail(f"expected {expected!r}, found {tok!r}")
        self.i += 1
        return tok

    def parse(self):
        self.parse_body([])
        return self.structs

    def parse_body(self, modules):
        while self.peek() is not None and self.peek() != "}":
            tok = self.peek()
            if tok == "module":
                self.take()
                name = self.take()
                self.take("{")
                self.parse_body(modules + [name])
                self.take("}")
                self.take(";")
            elif tok == "const":
                self.take()
                self.parse_type()
                name = self.take()
                self.take("=")
                value = self.take()
                if not value.isdigit():
                    self.fail(f"const {name}: only integer literals are supported")
                self.consts[name] = int(value)
                self.take(";")
            elif tok.startswith("@"):
                self.take()
                if tok not in ("@final",):
                    self.fail(f"annotation {tok} is not supported (only @final interoperates)")
            elif tok == "struct":
                self.take()
                s = Struct(modules, self.take(), self.path)
                self.take("{")
                while self.peek() != "}":
                    s.fields.append(self.parse_field(modules))
                self.take("}")
                self.take(";")
                self.structs.append(s)
                self.known[s.dds_name] = s
            else:
                self.fail(f"unexpected {tok!r}")

    def parse_type(self):
        words = [self.take()]
        if words[0] == "unsigned":
            words.append(self.take())
        if words[-1] == "long" and self.peek() == "long":
            words.append(self.take())
        return " ".join(words)

    def resolve(self, name, modules):
        while self.peek() == "::":
            self.take()
            name += "::" + self.take()
        for depth in range(len(modules), -1, -1):
            candidate = "::".join(modules[:depth] + [name])
            if candidate in self.known:
                return self.known[candidate]
        self.fail(f"unknown type {name!r}")

    def parse_field(self, modules):
        sequence = False
        if self.peek() == "sequence":
            self.take()
            self.take("<")
            type_name = self.parse_type()
            if self.peek() == ",":
                self.fail("bounded sequences are not supported")
            self.take(">")
            sequence = True
        else:
            type_name = self.parse_type()
        if type_name not in PRIMITIVES and type_name != "string":
            type_name = self.resolve(type_name, modules)
        name = self.take()
        array = None
        if self.peek() == "[":
            if sequence:
                self.fail("arrays of sequences are not supported")
            self.take()
            size = self.take()
            array = int(size) if size.isdigit() else self.consts.get(size)
            if array is None:
                self.fail(f"unknown array size {size!r}")
            self.take("]")
            if self.peek() == "[":
                self.fail("multi-dimensional arrays are not supported")
        self.take(";")
        return Field(type_name, name, array, sequence)


def neutral_elem(f):
    if f.is_struct:
        return f.type_name.neutral
    if f.type_name == "string":
        return "std::string"
    prim = PRIMITIVES[f.type_name]
    return "std::" + prim if prim.endswith("_t") else prim


def neutral_type(f):
    e = neutral_elem(f)
    if f.sequence:
        return f"std::vector<{e}>"
    if f.array:
        return f"std::array<{e}, {f.array}>"
    return e


def emit_header(stem, structs, consts, modules_of_consts):
    out = [f"// Generated by idl/gen_wire.py from {stem}.idl. Do not edit.", "#pragma once", "",
           "#include <array>", "#include <cstdint>", "#include <string>", "#include <vector>", "",
           '#include "scenebot/msg/type_ops.hpp"', ""]
    if consts:
        out.append(f"namespace {modules_of_consts} {{")
        for name, value in consts.items():
            out.append(f"inline constexpr std::uint32_t {name} = {value};")
        out.append("}")
        out.append("")
    for s in structs:
        out.append(f"namespace {s.neutral_ns} {{")
        out.append(f"/// Wire type `{s.dds_name}` ({s.idl_file.name}).")
        out.append(f"struct {s.neutral_name} {{")
        out.append(f'  static constexpr const char* kTypeName = "{s.dds_name}";')
        for f in s.fields:
            out.append(f"  {neutral_type(f)} {f.name}{{}};")
        out.append(f"  bool operator==(const {s.neutral_name}&) const = default;")
        out.append("};")
        out.append(f"/// The transport's vendor glue for {s.neutral_name} (found by argument-dependent lookup).")
        out.append(f"const ::scenebot::msg::TypeOps& dds_type_ops(const {s.neutral_name}*);")
        out.append("}")
        out.append("")
    return "\n".join(out) + "\n"


def emit_fill(stem, structs):
    out = [f"// Generated by idl/gen_wire.py from {stem}.idl. Do not edit.",
           "// Deterministic, field-distinct sample contents for wire round-trip tests.", "#pragma once", "",
           "#include <cstdint>", "#include <string>", "", f'#include "scenebot/msg/{stem}.hpp"', ""]
    for s in structs:
        out.append(f"namespace {s.neutral_ns} {{")
        out.append(f"inline void fill_sample({s.neutral_name}& m, std::uint32_t seed) {{")
        out.append("  std::uint32_t k = seed * 7919u;")
        for f in s.fields:
            target = f"m.{f.name}"
            if f.sequence:
                out.append(f"  {target}.resize((seed + {len(out)}u) % 5u + 1u);")
                out.append(f"  for (auto& e : {target}) {{")
                out.append("    " + fill_one("e", f))
                out.append("  }")
            elif f.array:
                out.append(f"  for (auto& e : {target}) {{")
                out.append("    " + fill_one("e", f))
                out.append("  }")
            else:
                out.append("  " + fill_one(target, f))
        out.append("  (void)k;")
        out.append("}")
        out.append("}")
        out.append("")
    return "\n".join(out) + "\n"


def fill_one(target, f):
    if f.is_struct:
        return f"fill_sample({target}, ++k);"
    t = f.type_name
    if t == "string":
        return f'{target} = "s" + std::to_string(++k);'
    if t == "boolean":
        return f"{target} = (++k % 2u) == 1u;"
    if t in ("float", "double"):
        return f"{target} = static_cast<{PRIMITIVES[t]}>(++k) * 0.25{'f' if t == 'float' else ''} - 3.0{'f' if t == 'float' else ''};"
    return f"{target} = static_cast<std::{PRIMITIVES[t]}>(++k * 2654435761u);" if t != "char" else f"{target} = static_cast<char>('a' + ++k % 26u);"


def emit_fast(stem, structs):
    out = [f"// Generated by idl/gen_wire.py from {stem}.idl. Do not edit.",
           "#include <new>", "", "#include <fastcdr/exceptions/Exception.h>", "",
           f'#include "scenebot/msg/{stem}.hpp"', f'#include "fastdds/{stem}.h"', f'#include "fastdds/{stem}PubSubTypes.h"', "",
           "namespace {", ""]
    # fastddsgen's deserialize() catches only NotEnoughMemoryException, but fastcdr also throws
    # BadParamException (an unknown encapsulation, a bool byte other than 0 or 1), and Fast DDS 2.9's
    # take catches nothing (ReadTakeCommand::deserialize_sample): one malformed sample from the network
    # would end the reader's process. It also ignores deserialize()'s verdict and hands the sample on,
    # so a refused sample is reset to its default value rather than left half overwritten.
    out.append("// The fastddsgen types with a deserialize() that refuses a payload it cannot decode instead of")
    out.append("// throwing (fastcdr's BadParamException, bad_alloc) and leaves a refused sample at its default value:")
    out.append("// Fast DDS 2.9's take() neither catches nor checks the verdict (gen_wire.py says more).")
    for s in structs:
        pst = s.fast + "PubSubType"
        out.append(f"class Checked_{s.mangled} final : public {pst} {{")
        out.append(" public:")
        out.append("  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {")
        out.append("    bool ok = false;")
        out.append("    try {")
        out.append(f"      ok = {pst}::deserialize(payload, data);")
        out.append("    } catch (const eprosima::fastcdr::exception::Exception&) {")
        out.append("    } catch (const std::bad_alloc&) {")
        out.append("    }")
        out.append(f"    if (!ok) *static_cast<{s.fast}*>(data) = {s.fast}();")
        out.append("    return ok;")
        out.append("  }")
        out.append("};")
    out.append("")
    for s in structs:
        out.append(f"[[maybe_unused]] void to_fast(const {s.neutral}& n, {s.fast}& w);")
        out.append(f"[[maybe_unused]] void from_fast(const {s.fast}& w, {s.neutral}& n);")
    out.append("")
    for s in structs:
        out.append(f"void to_fast(const {s.neutral}& n, {s.fast}& w) {{")
        for f in s.fields:
            if f.is_struct and f.sequence:
                out.append(f"  w.{f.name}().resize(n.{f.name}.size());")
                out.append(f"  for (std::size_t i = 0; i < n.{f.name}.size(); ++i) to_fast(n.{f.name}[i], w.{f.name}()[i]);")
            elif f.is_struct and f.array:
                out.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) to_fast(n.{f.name}[i], w.{f.name}()[i]);")
            elif f.is_struct:
                out.append(f"  to_fast(n.{f.name}, w.{f.name}());")
            else:
                out.append(f"  w.{f.name}(n.{f.name});")
        out.append("}")
        out.append(f"void from_fast(const {s.fast}& w, {s.neutral}& n) {{")
        for f in s.fields:
            if f.is_struct and f.sequence:
                out.append(f"  n.{f.name}.resize(w.{f.name}().size());")
                out.append(f"  for (std::size_t i = 0; i < n.{f.name}.size(); ++i) from_fast(w.{f.name}()[i], n.{f.name}[i]);")
            elif f.is_struct and f.array:
                out.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) from_fast(w.{f.name}()[i], n.{f.name}[i]);")
            elif f.is_struct:
                out.append(f"  from_fast(w.{f.name}(), n.{f.name});")
            else:
                out.append(f"  n.{f.name} = w.{f.name}();")
        out.append("}")
        out.append("")
    out.append("}  // namespace")
    out.append("")
    out.append("namespace scenebot::msg::fast_ops {")
    for s in structs:
        pst = s.fast + "PubSubType"
        out.append(f"extern const FastTypeOps {s.mangled};  // external linkage: type_ops.cpp refers to it")
        out.append(f"const FastTypeOps {s.mangled}{{")
        out.append(f"    []() -> void* {{ return static_cast<eprosima::fastdds::dds::TopicDataType*>(new Checked_{s.mangled}()); }},")
        out.append(f"    []() -> void* {{ return new {s.fast}(); }},")
        out.append(f"    [](void* w) {{ delete static_cast<{s.fast}*>(w); }},")
        out.append(f"    [](const void* n, void* w) {{ to_fast(*static_cast<const {s.neutral}*>(n), *static_cast<{s.fast}*>(w)); }},")
        out.append(f"    [](const void* w, void* n) {{ from_fast(*static_cast<const {s.fast}*>(w), *static_cast<{s.neutral}*>(n)); }},")
        out.append("};")
    out.append("}  // namespace scenebot::msg::fast_ops")
    # fastddsgen's accessors (w.q(), w.motor_state()) are out-of-line functions of its .cxx: compiled
    # apart, each is a call, ~400 per LowState_ and direction (Fast DDS one hop 1.15-1.25x bare, issue
    # #22). Compiled here, in this translation unit (and nowhere else, idl/CMakeLists.txt), GCC inlines
    # them into the conversions above. Last in the file: its `using namespace` reaches nothing of ours.
    out.append("")
    out.append("// fastddsgen's type implementation, in this translation unit so that its accessors inline above.")
    out.append(f'#include "fastdds/{stem}.cxx"')
    return "\n".join(out) + "\n"


def fixed_size(s):
    """No sequence and no string, here or in a nested struct: the C struct owns no heap memory."""
    return all(not f.sequence and f.type_name != "string" and (not f.is_struct or fixed_size(f.type_name))
               for f in s.fields)


def emit_cyclone(stem, structs):
    out = [f"// Generated by idl/gen_wire.py from {stem}.idl. Do not edit.",
           "#include <algorithm>", "#include <cstddef>", "#include <cstring>", "#include <type_traits>", "",
           f'#include "scenebot/msg/{stem}.hpp"',
           "#include <dds/dds.h>", f'#include "cyclonedds/{stem}.h"', "", "namespace {", ""]
    for s in structs:
        out.append(f"[[maybe_unused]] void to_cyc(const {s.neutral}& n, {s.c_ref}& w);")
        out.append(f"[[maybe_unused]] void from_cyc(const {s.c_ref}& w, {s.neutral}& n);")
    out.append("")
    # A fixed-size struct whose neutral and C layouts agree field by field (offset and size, nested
    # structs alike; proved here at compile time) converts with one memcpy: member-wise, LowState_'s
    # ~80 small array copies cost ~0.65 us each way, a quarter of a local Cyclone hop.
    for s in structs:
        if not fixed_size(s):
            continue
        conds = [f"std::is_trivially_copyable_v<{s.neutral}>", f"std::is_standard_layout_v<{s.neutral}>",
                 f"sizeof({s.neutral}) == sizeof({s.c_ref})"]
        for f in s.fields:
            conds.append(f"offsetof({s.neutral}, {f.name}) == offsetof({s.c_ref}, {f.name})")
            conds.append(f"sizeof({s.neutral}::{f.name}) == sizeof({s.c_ref}::{f.name})")
            if f.is_struct:
                conds.append(f"kSameLayout_{f.type_name.mangled}")
        out.append(f"constexpr bool kSameLayout_{s.mangled} =")
        out.append("    " + " &&\n    ".join(conds) + ";")
    out.append("")
    for s in structs:
        same = f"kSameLayout_{s.mangled}" if fixed_size(s) else None
        # Writers: the sample is zeroed by the caller; buffers come from dds_alloc so that
        # dds_sample_free(..., DDS_FREE_CONTENTS) releases them.
        out.append(f"void to_cyc(const {s.neutral}& n, {s.c_ref}& w) {{")
        if same:
            out.append(f"  if constexpr ({same}) {{")
            out.append("    std::memcpy(&w, static_cast<const void*>(&n), sizeof w);")
            out.append("    return;")
            out.append("  }")
        for f in s.fields:
            src, dst = f"n.{f.name}", f"w.{f.name}"
            if f.sequence:
                elem = f.type_name.c_ref if f.is_struct else "std::remove_pointer_t<decltype(" + dst + "._buffer)>"
                out.append(f"  {dst}._length = {dst}._maximum = static_cast<uint32_t>({src}.size());")
                out.append(f"  {dst}._release = true;")
                out.append(f"  {dst}._buffer = {src}.empty() ? nullptr : static_cast<{elem}*>(dds_alloc(sizeof({elem}) * {src}.size()));")
                if f.is_struct:
                    out.append(f"  if ({dst}._buffer) std::memset({dst}._buffer, 0, sizeof({elem}) * {src}.size());")
                    out.append(f"  for (std::size_t i = 0; i < {src}.size(); ++i) to_cyc({src}[i], {dst}._buffer[i]);")
                elif f.type_name == "string":
                    out.append(f"  for (std::size_t i = 0; i < {src}.size(); ++i) {dst}._buffer[i] = dds_string_dup({src}[i].c_str());")
                else:
                    out.append(f"  std::copy({src}.begin(), {src}.end(), {dst}._buffer);")
            elif f.array:
                if f.is_struct:
                    out.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) to_cyc({src}[i], {dst}[i]);")
                elif f.type_name == "string":
                    out.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) {dst}[i] = dds_string_dup({src}[i].c_str());")
                else:
                    out.append(f"  std::copy({src}.begin(), {src}.end(), {dst});")
            elif f.is_struct:
                out.append(f"  to_cyc({src}, {dst});")
            elif f.type_name == "string":
                out.append(f"  {dst} = dds_string_dup({src}.c_str());")
            else:
                out.append(f"  {dst} = {src};")
        out.append("}")
        out.append(f"void from_cyc(const {s.c_ref}& w, {s.neutral}& n) {{")
        if same:
            out.append(f"  if constexpr ({same}) {{")
            out.append("    std::memcpy(static_cast<void*>(&n), &w, sizeof n);  // trivially copyable, checked above")
            out.append("    return;")
            out.append("  }")
        for f in s.fields:
            src, dst = f"w.{f.name}", f"n.{f.name}"
            if f.sequence:
                out.append(f"  {dst}.resize({src}._length);")
                if f.is_struct:
                    out.append(f"  for (std::size_t i = 0; i < {dst}.size(); ++i) from_cyc({src}._buffer[i], {dst}[i]);")
                elif f.type_name == "string":
                    out.append(f"  for (std::size_t i = 0; i < {dst}.size(); ++i) {dst}[i] = {src}._buffer[i] ? {src}._buffer[i] : \"\";")
                else:
                    out.append(f"  if ({src}._length) std::copy({src}._buffer, {src}._buffer + {src}._length, {dst}.begin());")
            elif f.array:
                if f.is_struct:
                    out.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) from_cyc({src}[i], {dst}[i]);")
                elif f.type_name == "string":
                    out.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) {dst}[i] = {src}[i] ? {src}[i] : \"\";")
                else:
                    out.append(f"  std::copy({src}, {src} + {f.array}, {dst}.begin());")
            elif f.is_struct:
                out.append(f"  from_cyc({src}, {dst});")
            elif f.type_name == "string":
                out.append(f"  {dst} = {src} ? {src} : \"\";")
            else:
                out.append(f"  {dst} = {src};")
        out.append("}")
        out.append("")
    out.append("}  // namespace")
    out.append("")
    out.append("namespace scenebot::msg::cyclone_ops {")
    for s in structs:
        out.append(f"extern const CycloneTypeOps {s.mangled};  // external linkage: type_ops.cpp refers to it")
        out.append(f"const CycloneTypeOps {s.mangled}{{")
        out.append(f"    &{s.c_ref}_desc,")
        out.append(f"    sizeof({s.c_ref}),")
        out.append(f"    [](const void* n, void* w) {{ to_cyc(*static_cast<const {s.neutral}*>(n), *static_cast<{s.c_ref}*>(w)); }},")
        out.append(f"    [](const void* w, void* n) {{ from_cyc(*static_cast<const {s.c_ref}*>(w), *static_cast<{s.neutral}*>(n)); }},")
        out.append("};")
    out.append("}  // namespace scenebot::msg::cyclone_ops")
    return "\n".join(out) + "\n"


def emit_type_ops(stem, structs):
    out = [f"// Generated by idl/gen_wire.py from {stem}.idl. Do not edit.",
           f'#include "scenebot/msg/{stem}.hpp"', "", "namespace scenebot::msg {",
           "#if SCENEBOT_WITH_FASTDDS", "namespace fast_ops {"]
    out += [f"extern const FastTypeOps {s.mangled};" for s in structs]
    out += ["}", "#endif", "#if SCENEBOT_WITH_CYCLONEDDS", "namespace cyclone_ops {"]
    out += [f"extern const CycloneTypeOps {s.mangled};" for s in structs]
    out += ["}", "#endif", "}  // namespace scenebot::msg", ""]
    for s in structs:
        out.append(f"namespace {s.neutral_ns} {{")
        out.append(f"const ::scenebot::msg::TypeOps& dds_type_ops(const {s.neutral_name}*) {{")
        out.append("  static const ::scenebot::msg::TypeOps ops{")
        out.append(f'      "{s.dds_name}",')
        out.append("#if SCENEBOT_WITH_FASTDDS")
        out.append(f"      &::scenebot::msg::fast_ops::{s.mangled},")
        out.append("#else")
        out.append("      nullptr,")
        out.append("#endif")
        out.append("#if SCENEBOT_WITH_CYCLONEDDS")
        out.append(f"      &::scenebot::msg::cyclone_ops::{s.mangled},")
        out.append("#else")
        out.append("      nullptr,")
        out.append("#endif")
        out.append("  };")
        out.append("  return ops;")
        out.append("}")
        out.append("}")
        out.append("")
    return "\n".join(out) + "\n"


def write_if_changed(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def main(argv):
    if len(argv) < 3:
        print("usage: gen_wire.py OUT_DIR FILE.idl...", file=sys.stderr)
        return 2
    out_dir = pathlib.Path(argv[1])
    known = {}
    all_structs = []
    try:
        for idl in argv[2:]:
            path = pathlib.Path(idl)
            parser = Parser(path, known)
            structs = parser.parse()
            stem = path.stem
            ns = structs[0].neutral_ns if structs else stem
            inc = out_dir / "include" / "scenebot" / "msg"
            write_if_changed(inc / f"{stem}.hpp", emit_header(stem, structs, parser.consts, ns))
            write_if_changed(inc / f"{stem}_fill.hpp", emit_fill(stem, structs))
            write_if_changed(out_dir / "src" / f"{stem}_fastdds.cpp", emit_fast(stem, structs))
            write_if_changed(out_dir / "src" / f"{stem}_cyclonedds.cpp", emit_cyclone(stem, structs))
            write_if_changed(out_dir / "src" / f"{stem}_type_ops.cpp", emit_type_ops(stem, structs))
            all_structs += [(stem, s) for s in structs]
    except (IdlError, OSError) as e:
        print(f"gen_wire: {e}", file=sys.stderr)
        return 1
    lines = ["// Generated by idl/gen_wire.py. Do not edit.", "#pragma once", ""]
    lines += sorted({f'#include "scenebot/msg/{stem}_fill.hpp"' for stem, _ in all_structs})
    lines += ["", "/// X-macro over every wire type: X(neutral C++ type).", "#define SCENEBOT_WIRE_TYPES(X) \\"]
    lines += [f"  X({s.neutral}) \\" for _, s in all_structs]
    lines += ["", "", "namespace scenebot::msg {", "/// Every wire type as a template argument pack: WireTypeList<std::tuple> is a tuple of them all.",
              "template <template <class...> class List>", "using WireTypeList = List<"]
    lines += [f"    {s.neutral}{',' if i + 1 < len(all_structs) else '>;'}" for i, (_, s) in enumerate(all_structs)]
    lines += ["}  // namespace scenebot::msg", ""]
    write_if_changed(out_dir / "include" / "scenebot" / "msg" / "all_types.hpp", "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
