#include "vtkOpenDXReader.h"

#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkOpenDXReader);

namespace
{
/// A syntax or consistency error: the message and the header line it refers to.
struct DxError
{
  std::string Message;
  int Line;
};

struct DxArray
{
  std::string Id;
  int Line = 0;
  int VtkType = VTK_FLOAT;
  int TypeSize = 4;
  int Components = 1;
  long long Items = -1;
  bool Binary = false;
  bool BigEndian = false; ///< only for binary data
  bool Follows = false;   ///< `data follows`: Offset is absolute
  std::size_t Offset = 0; ///< else relative to the data section
  std::string Dep;        ///< "positions", "connections" or empty
};

struct DxGridPositions
{
  std::string Id;
  int Line = 0;
  std::vector<long long> Counts;
  std::vector<double> Origin;
  std::vector<std::vector<double>> Deltas;
};

struct DxConnections
{
  std::string Id;
  int Line = 0;
  std::vector<long long> Counts;
};

struct DxField
{
  std::string Id;
  int Line = 0;
  std::vector<std::pair<std::string, std::string>> Components; ///< name -> object id
  std::string Find(const std::string& name) const
  {
    for (const auto& c : this->Components)
    {
      if (c.first == name)
      {
        return c.second;
      }
    }
    return std::string();
  }
};

/// The header's tokens: words, numbers, quoted strings; `#` comments skipped.
class Lexer
{
public:
  explicit Lexer(const std::string& text)
    : Text(text)
  {
  }

  /// The next token; false at the end of the text.
  bool Next(std::string& token, bool* quoted = nullptr)
  {
    this->SkipSpace();
    if (this->Pos >= this->Text.size())
    {
      return false;
    }
    this->TokenLine = this->Line;
    const char c = this->Text[this->Pos];
    if (quoted)
    {
      *quoted = c == '"';
    }
    if (c == '"')
    {
      const std::size_t close = this->Text.find_first_of("\"\n", this->Pos + 1);
      if (close == std::string::npos || this->Text[close] != '"')
      {
        throw DxError{ "unterminated quoted string", this->Line };
      }
      token.assign(this->Text, this->Pos + 1, close - this->Pos - 1);
      this->Pos = close + 1;
      return true;
    }
    const std::size_t end = this->Text.find_first_of(" \t\r\n\f\v\"#", this->Pos);
    const std::size_t stop = end == std::string::npos ? this->Text.size() : end;
    token.assign(this->Text, this->Pos, stop - this->Pos);
    this->Pos = stop;
    return true;
  }

  /// The next token without consuming it ("" at the end).
  std::string Peek()
  {
    const std::size_t pos = this->Pos;
    const int line = this->Line;
    std::string token;
    if (!this->Next(token))
    {
      token.clear();
    }
    this->Pos = pos;
    this->Line = line;
    return token;
  }

  std::string Expect(const char* what)
  {
    std::string token;
    if (!this->Next(token))
    {
      throw DxError{ std::string("unexpected end of file, expected ") + what, this->Line };
    }
    return token;
  }

  /// Moves to the start of the next line (where `data follows` values begin).
  void SkipToNextLine()
  {
    const std::size_t nl = this->Text.find('\n', this->Pos);
    this->Pos = nl == std::string::npos ? this->Text.size() : nl + 1;
    this->Line += nl == std::string::npos ? 0 : 1;
  }

  /// Skips n bytes (binary data that follows), counting the lines in them.
  void SkipBytes(std::size_t n)
  {
    const std::size_t stop = std::min(this->Text.size(), this->Pos + n);
    this->Line += static_cast<int>(std::count(this->Text.begin() + this->Pos, this->Text.begin() + stop, '\n'));
    this->Pos = stop;
  }

  /// Skips `count` white-space separated words (ASCII values that follow).
  void SkipWords(long long count)
  {
    std::string token;
    for (long long i = 0; i < count; ++i)
    {
      if (!this->Next(token))
      {
        throw DxError{ "the file ends inside the data (" + std::to_string(i) + " of " +
            std::to_string(count) + " values)",
          this->Line };
      }
    }
  }

  std::size_t Pos = 0;
  int Line = 1;
  int TokenLine = 1;

private:
  void SkipSpace()
  {
    while (this->Pos < this->Text.size())
    {
      const char c = this->Text[this->Pos];
      if (c == '\n')
      {
        ++this->Line;
        ++this->Pos;
      }
      else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v')
      {
        ++this->Pos;
      }
      else if (c == '#')
      {
        const std::size_t nl = this->Text.find('\n', this->Pos);
        this->Pos = nl == std::string::npos ? this->Text.size() : nl;
      }
      else
      {
        break;
      }
    }
  }

  const std::string& Text;
};

bool ParseDouble(const std::string& s, double& value)
{
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (first != last && *first == '+')
  {
    ++first; // from_chars does not take a leading '+'
  }
  const auto r = std::from_chars(first, last, value);
  return r.ec == std::errc() && r.ptr == last && std::isfinite(value);
}

bool ParseCount(const std::string& s, long long& value)
{
  const auto r = std::from_chars(s.data(), s.data() + s.size(), value);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool IsNumber(const std::string& s)
{
  double v;
  return !s.empty() && ParseDouble(s, v);
}

double ExpectDouble(Lexer& lex, const char* what)
{
  const std::string token = lex.Expect(what);
  double v;
  if (!ParseDouble(token, v))
  {
    throw DxError{ std::string(what) + " is not a finite number: '" + token + "'", lex.TokenLine };
  }
  return v;
}

long long ExpectCount(Lexer& lex, const char* what, long long lo)
{
  const std::string token = lex.Expect(what);
  long long v;
  if (!ParseCount(token, v) || v < lo)
  {
    throw DxError{ std::string(what) + " must be an integer >= " + std::to_string(lo) + ", not '" +
        token + "'",
      lex.TokenLine };
  }
  return v;
}

/// counts N0 [N1 [N2]]: 1 to 3 integers >= 1.
std::vector<long long> ReadCounts(Lexer& lex)
{
  std::vector<long long> counts;
  while (counts.size() < 4)
  {
    long long v;
    const std::string next = lex.Peek();
    if (!ParseCount(next, v))
    {
      break;
    }
    counts.push_back(ExpectCount(lex, "a count", 1));
  }
  if (counts.empty() || counts.size() > 3)
  {
    throw DxError{ "counts must be 1 to 3 integers (a grid of 1 to 3 dimensions)", lex.TokenLine };
  }
  return counts;
}

/// A row of 1 to 3 numbers (origin or delta).
std::vector<double> ReadVector(Lexer& lex, const char* what)
{
  std::vector<double> v;
  while (v.size() < 4 && IsNumber(lex.Peek()))
  {
    v.push_back(ExpectDouble(lex, what));
  }
  if (v.empty() || v.size() > 3)
  {
    throw DxError{ std::string(what) + " must have 1 to 3 components", lex.TokenLine };
  }
  return v;
}

bool SetType(const std::string& name, DxArray& a)
{
  static const struct
  {
    const char* Name;
    int VtkType, Size;
  } types[] = {
    { "double", VTK_DOUBLE, 8 },
    { "float", VTK_FLOAT, 4 },
    { "int", VTK_INT, 4 },
    { "uint", VTK_UNSIGNED_INT, 4 },
    { "short", VTK_SHORT, 2 },
    { "ushort", VTK_UNSIGNED_SHORT, 2 },
    { "byte", VTK_SIGNED_CHAR, 1 },
    { "ubyte", VTK_UNSIGNED_CHAR, 1 },
  };
  for (const auto& t : types)
  {
    if (name == t.Name)
    {
      a.VtkType = t.VtkType;
      a.TypeSize = t.Size;
      return true;
    }
  }
  return false;
}

bool NativeBigEndian()
{
  const std::uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 0;
}

/// What the header says, and where the data section starts.
struct DxFile
{
  std::vector<DxArray> Arrays;
  std::vector<DxGridPositions> Positions;
  std::vector<DxConnections> Connections;
  std::vector<DxField> Fields;
  std::size_t DataSection = std::string::npos; ///< after `end`; npos without `end`
};

/// Reads an array object's clauses up to and including its `data` clause.
void ReadArray(Lexer& lex, const std::string& text, DxArray& a)
{
  bool rankGiven = false;
  long long rank = 0;
  a.BigEndian = NativeBigEndian();
  for (;;)
  {
    const std::string key = lex.Expect("'data' in the array object");
    if (key == "type")
    {
      const std::string t = lex.Expect("a type");
      if (!SetType(t, a))
      {
        throw DxError{ "type '" + t + "' is not supported (double, float, int, uint, short, "
                                      "ushort, byte, ubyte)",
          lex.TokenLine };
      }
    }
    else if (key == "category")
    {
      const std::string c = lex.Expect("a category");
      if (c != "real")
      {
        throw DxError{ "category '" + c + "' is not supported (only real)", lex.TokenLine };
      }
    }
    else if (key == "rank")
    {
      rank = ExpectCount(lex, "the rank", 0);
      rankGiven = true;
      if (rank > 1)
      {
        throw DxError{ "rank " + std::to_string(rank) + " is not supported (0 or 1)", lex.TokenLine };
      }
    }
    else if (key == "shape")
    {
      a.Components = static_cast<int>(ExpectCount(lex, "the shape", 1));
      if (a.Components > 64)
      {
        throw DxError{ "shape " + std::to_string(a.Components) + " is too large (at most 64)",
          lex.TokenLine };
      }
    }
    else if (key == "items")
    {
      a.Items = ExpectCount(lex, "the item count", 1);
    }
    else if (key == "msb" || key == "lsb")
    {
      a.BigEndian = key == "msb";
    }
    else if (key == "ascii" || key == "text")
    {
      a.Binary = false;
    }
    else if (key == "binary" || key == "ieee")
    {
      a.Binary = true;
    }
    else if (key == "data")
    {
      const std::string where = lex.Expect("'follows' or an offset after 'data'");
      long long offset;
      if (where == "follows")
      {
        a.Follows = true;
      }
      else if (where == "file")
      {
        throw DxError{ "data in another file ('data file') is not supported", lex.TokenLine };
      }
      else if (ParseCount(where, offset) && offset >= 0)
      {
        a.Offset = static_cast<std::size_t>(offset);
      }
      else
      {
        throw DxError{ "'data " + where + "': expected 'follows' or a byte offset", lex.TokenLine };
      }
      break;
    }
    else
    {
      throw DxError{ "unknown keyword '" + key + "' in an array object", lex.TokenLine };
    }
  }
  if (a.Items < 0)
  {
    throw DxError{ "the array has no 'items' count", a.Line };
  }
  if (rankGiven && rank == 0)
  {
    a.Components = 1; // a scalar; a shape given with rank 0 is ignored
  }
  if (a.Items > std::numeric_limits<long long>::max() / a.Components / 8)
  {
    throw DxError{ "the item count " + std::to_string(a.Items) + " is too large", a.Line };
  }
  const long long values = a.Items * a.Components;
  if (a.Follows)
  {
    lex.SkipToNextLine();
    a.Offset = lex.Pos;
    if (a.Binary)
    {
      const std::size_t bytes = static_cast<std::size_t>(values) * a.TypeSize;
      if (a.Offset + bytes > text.size())
      {
        throw DxError{ "the file ends inside the binary data (" + std::to_string(bytes) +
            " bytes needed after line " + std::to_string(a.Line) + ")",
          a.Line };
      }
      lex.SkipBytes(bytes);
    }
    else
    {
      lex.SkipWords(values);
    }
  }
}

DxFile ParseHeader(const std::string& text)
{
  DxFile file;
  Lexer lex(text);
  // The object that `attribute`, `component`, `origin` and `delta` lines belong to.
  enum class Current
  {
    None,
    Array,
    Positions,
    Connections,
    Field
  } current = Current::None;
  std::string token;
  while (lex.Next(token))
  {
    const int line = lex.TokenLine;
    if (token == "end")
    {
      lex.SkipToNextLine();
      file.DataSection = lex.Pos;
      break;
    }
    if (token == "object")
    {
      bool quoted = false;
      std::string id;
      if (!lex.Next(id, &quoted))
      {
        throw DxError{ "unexpected end of file after 'object'", line };
      }
      if (lex.Expect("'class'") != "class")
      {
        throw DxError{ "expected 'class' after 'object " + id + "'", lex.TokenLine };
      }
      const std::string cls = lex.Expect("a class name");
      if (cls == "array")
      {
        DxArray a;
        a.Id = id;
        a.Line = line;
        ReadArray(lex, text, a);
        file.Arrays.push_back(a);
        current = Current::Array;
      }
      else if (cls == "gridpositions" || cls == "gridconnections")
      {
        if (lex.Expect("'counts'") != "counts")
        {
          throw DxError{ "expected 'counts' in the " + cls + " object", lex.TokenLine };
        }
        const std::vector<long long> counts = ReadCounts(lex);
        if (cls == "gridpositions")
        {
          file.Positions.push_back({ id, line, counts, {}, {} });
          current = Current::Positions;
        }
        else
        {
          file.Connections.push_back({ id, line, counts });
          current = Current::Connections;
        }
      }
      else if (cls == "field")
      {
        DxField f;
        f.Id = id;
        f.Line = line;
        file.Fields.push_back(f);
        current = Current::Field;
      }
      else
      {
        throw DxError{ "object class '" + cls +
            "' is not supported (array, gridpositions, gridconnections, field)",
          line };
      }
    }
    else if (token == "attribute")
    {
      const std::string name = lex.Expect("an attribute name");
      const std::string kind = lex.Expect("'string' or 'number'");
      if (kind != "string" && kind != "number")
      {
        throw DxError{ "attribute \"" + name + "\": expected 'string' or 'number', not '" + kind + "'",
          lex.TokenLine };
      }
      const std::string value = lex.Expect("an attribute value");
      if (name == "dep" && current == Current::Array)
      {
        file.Arrays.back().Dep = value;
      }
    }
    else if (token == "component")
    {
      if (current != Current::Field)
      {
        throw DxError{ "'component' outside a field object", line };
      }
      const std::string name = lex.Expect("a component name");
      std::string id = lex.Expect("a component value");
      if (id == "value")
      {
        id = lex.Expect("a component value");
      }
      file.Fields.back().Components.emplace_back(name, id);
    }
    else if (token == "origin" || token == "delta")
    {
      if (current != Current::Positions)
      {
        throw DxError{ "'" + token + "' outside a gridpositions object", line };
      }
      DxGridPositions& g = file.Positions.back();
      if (token == "origin")
      {
        if (!g.Origin.empty())
        {
          throw DxError{ "a second 'origin'", line };
        }
        g.Origin = ReadVector(lex, "origin");
      }
      else
      {
        g.Deltas.push_back(ReadVector(lex, "delta"));
      }
    }
    else
    {
      throw DxError{ "unexpected '" + token + "' (not an OpenDX header keyword)", line };
    }
  }
  return file;
}

template <typename T>
T FromBytes(const unsigned char* p, bool swap)
{
  unsigned char b[sizeof(T)];
  for (std::size_t i = 0; i < sizeof(T); ++i)
  {
    b[i] = swap ? p[sizeof(T) - 1 - i] : p[i];
  }
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

double BinaryValue(const DxArray& a, const unsigned char* p)
{
  const bool swap = a.BigEndian != NativeBigEndian();
  switch (a.VtkType)
  {
    case VTK_DOUBLE:
      return FromBytes<double>(p, swap);
    case VTK_FLOAT:
      return FromBytes<float>(p, swap);
    case VTK_INT:
      return FromBytes<std::int32_t>(p, swap);
    case VTK_UNSIGNED_INT:
      return FromBytes<std::uint32_t>(p, swap);
    case VTK_SHORT:
      return FromBytes<std::int16_t>(p, swap);
    case VTK_UNSIGNED_SHORT:
      return FromBytes<std::uint16_t>(p, swap);
    case VTK_SIGNED_CHAR:
      return FromBytes<std::int8_t>(p, swap);
    default:
      return FromBytes<std::uint8_t>(p, swap);
  }
}

/// The range of values a VTK type holds exactly.
void TypeRange(int vtkType, double& lo, double& hi)
{
  switch (vtkType)
  {
    case VTK_DOUBLE:
      lo = -std::numeric_limits<double>::max();
      hi = std::numeric_limits<double>::max();
      return;
    case VTK_FLOAT:
      lo = -std::numeric_limits<float>::max();
      hi = std::numeric_limits<float>::max();
      return;
    case VTK_INT:
      lo = std::numeric_limits<std::int32_t>::min();
      hi = std::numeric_limits<std::int32_t>::max();
      return;
    case VTK_UNSIGNED_INT:
      lo = 0;
      hi = std::numeric_limits<std::uint32_t>::max();
      return;
    case VTK_SHORT:
      lo = std::numeric_limits<std::int16_t>::min();
      hi = std::numeric_limits<std::int16_t>::max();
      return;
    case VTK_UNSIGNED_SHORT:
      lo = 0;
      hi = std::numeric_limits<std::uint16_t>::max();
      return;
    case VTK_SIGNED_CHAR:
      lo = -128;
      hi = 127;
      return;
    default:
      lo = 0;
      hi = 255;
      return;
  }
}
/// The grid geometry in VTK's order and the values (what RequestInformation reads).
struct DxGrid
{
  int Dimensions[3] = { 1, 1, 1 }; ///< points
  double Spacing[3] = { 1, 1, 1 };
  double Origin[3] = { 0, 0, 0 };
  bool CellData = false;
  vtkSmartPointer<vtkDataArray> Values; ///< in VTK's order (x fastest)
};

/// The objects of the field to read: by name, or the first field; a lone array and
/// gridpositions without a field.
struct DxSelection
{
  const DxArray* Array = nullptr;
  const DxGridPositions* Positions = nullptr;
  std::string ConnectionsId, FieldName;
};

DxSelection SelectField(const DxFile& file, const std::string& wanted)
{
  std::string dataId, positionsId, connectionsId, fieldName;
  const DxField* field = nullptr;
  for (const DxField& f : file.Fields)
  {
    if (wanted.empty() || f.Id == wanted)
    {
      field = &f;
      break;
    }
  }
  if (field)
  {
    dataId = field->Find("data");
    positionsId = field->Find("positions");
    connectionsId = field->Find("connections");
    fieldName = field->Id;
    if (dataId.empty() || positionsId.empty())
    {
      throw DxError{ "field \"" + field->Id + "\" lacks a 'data' or 'positions' component",
        field->Line };
    }
  }
  else if (!wanted.empty())
  {
    std::string names;
    for (const DxField& f : file.Fields)
    {
      names += (names.empty() ? "\"" : ", \"") + f.Id + "\"";
    }
    throw DxError{ "no field named \"" + wanted + "\" (the file has " +
        (names.empty() ? std::string("none") : names) + ")",
      1 };
  }
  else if (file.Arrays.size() == 1 && file.Positions.size() == 1)
  {
    dataId = file.Arrays[0].Id;
    positionsId = file.Positions[0].Id;
    fieldName = "data";
  }
  else
  {
    throw DxError{ "no field object (and not exactly one array and one gridpositions)", 1 };
  }
  const DxArray* array = nullptr;
  for (const DxArray& a : file.Arrays)
  {
    array = a.Id == dataId ? &a : array;
  }
  const DxGridPositions* positions = nullptr;
  for (const DxGridPositions& g : file.Positions)
  {
    positions = g.Id == positionsId ? &g : positions;
  }
  if (!array)
  {
    throw DxError{ "the field's data object " + dataId + " is not an array of this file", 1 };
  }
  if (!positions)
  {
    throw DxError{ "the field's positions object " + positionsId +
        " is not a gridpositions object of this file (irregular positions are not supported)",
      1 };
  }
  const std::size_t dims = positions->Counts.size();
  if (positions->Origin.empty())
  {
    throw DxError{ "the gridpositions object has no origin", positions->Line };
  }
  const std::size_t space = positions->Origin.size();
  if (positions->Deltas.size() != dims)
  {
    throw DxError{ "the gridpositions object has " + std::to_string(positions->Deltas.size()) +
        " deltas for " + std::to_string(dims) + " counts",
      positions->Line };
  }
  for (const auto& d : positions->Deltas)
  {
    if (d.size() != space)
    {
      throw DxError{ "a delta has " + std::to_string(d.size()) + " components, the origin " +
          std::to_string(space),
        positions->Line };
    }
  }
  if (!connectionsId.empty())
  {
    for (const DxConnections& c : file.Connections)
    {
      if (c.Id == connectionsId && c.Counts != positions->Counts)
      {
        throw DxError{ "the gridconnections counts differ from the gridpositions counts", c.Line };
      }
    }
  }
  return { array, positions, connectionsId, fieldName };
}

/// Where the field's points are: axis[p] is the world axis of DX axis p, reversed[p]
/// whether its delta is negative; the grid's dimensions, spacing and origin.
void PlaceOnAxes(const DxGridPositions* positions, int axis[3], bool reversed[3],
  long long& points, long long& cells, DxGrid& grid)
{
  const std::size_t dims = positions->Counts.size();
  const std::size_t space = positions->Origin.size();
  bool used[3] = { false, false, false };
  for (std::size_t p = 0; p < dims; ++p)
  {
    int nonZero = 0;
    for (std::size_t a = 0; a < space; ++a)
    {
      if (positions->Deltas[p][a] != 0)
      {
        ++nonZero;
        axis[p] = static_cast<int>(a);
      }
    }
    if (nonZero > 1)
    {
      throw DxError{ "delta " + std::to_string(p + 1) +
          " is oblique (two non-zero components): vtkImageData needs axis-aligned deltas",
        positions->Line };
    }
    if (nonZero == 0)
    {
      if (positions->Counts[p] > 1)
      {
        throw DxError{ "delta " + std::to_string(p + 1) + " is zero", positions->Line };
      }
      axis[p] = -1; // one point thick: any free axis
      continue;
    }
    if (used[axis[p]])
    {
      throw DxError{ "two deltas lie along the same axis", positions->Line };
    }
    used[axis[p]] = true;
    reversed[p] = positions->Deltas[p][axis[p]] < 0;
  }
  for (std::size_t p = 0; p < dims; ++p)
  {
    for (int a = 0; axis[p] < 0 && a < 3; ++a)
    {
      if (!used[a])
      {
        axis[p] = a;
        used[a] = true;
      }
    }
  }
  points = 1;
  cells = 1;
  for (std::size_t p = 0; p < dims; ++p)
  {
    const long long n = positions->Counts[p];
    if (n > (1LL << 31) / points)
    {
      throw DxError{ "the grid has too many points", positions->Line };
    }
    points *= n;
    cells *= std::max(1LL, n - 1);
    grid.Dimensions[axis[p]] = static_cast<int>(n);
    const double d = positions->Deltas[p][std::min<std::size_t>(axis[p], space - 1)];
    grid.Spacing[axis[p]] = static_cast<std::size_t>(axis[p]) < space && d != 0 ? std::abs(d) : 1;
  }
  for (std::size_t a = 0; a < 3; ++a)
  {
    grid.Origin[a] = a < space ? positions->Origin[a] : 0;
  }
  for (std::size_t p = 0; p < dims; ++p)
  {
    if (reversed[p])
    {
      grid.Origin[axis[p]] += (positions->Counts[p] - 1) * positions->Deltas[p][axis[p]];
    }
  }
}

/// Reads the selected array's values (checking first that the file holds them) into
/// grid.Values, reordered from the file's order (last index fastest) to VTK's.
void ReadValues(const std::string& text, const DxFile& file, const DxSelection& selection,
  const int axis[3], const bool reversed[3], long long points, long long cells, DxGrid& grid)
{
  const DxArray* array = selection.Array;
  const DxGridPositions* positions = selection.Positions;
  const std::string& fieldName = selection.FieldName;
  const std::size_t dims = positions->Counts.size();
  // Point or cell data.
  if (array->Dep == "connections" || (array->Dep.empty() && array->Items == cells && cells != points))
  {
    grid.CellData = true;
  }
  else if (!array->Dep.empty() && array->Dep != "positions")
  {
    throw DxError{ "dep \"" + array->Dep + "\" is not supported (positions or connections)",
      array->Line };
  }
  const long long expected = grid.CellData ? cells : points;
  if (array->Items != expected)
  {
    throw DxError{ "the array has " + std::to_string(array->Items) + " items, the grid " +
        std::to_string(expected) + (grid.CellData ? " cells" : " points"),
      array->Line };
  }

  // Where the values are, and that the file holds them, before allocating.
  std::size_t start = array->Offset;
  if (!array->Follows)
  {
    if (file.DataSection == std::string::npos)
    {
      throw DxError{ "data at offset " + std::to_string(array->Offset) +
          " but no 'end' line before the data section",
        array->Line };
    }
    start = file.DataSection + array->Offset;
  }
  const long long values = array->Items * array->Components;
  if (array->Binary)
  {
    if (start > text.size() || static_cast<std::size_t>(values) * array->TypeSize > text.size() - start)
    {
      throw DxError{ "the file ends inside the binary data (" +
          std::to_string(values * array->TypeSize) + " bytes from byte " + std::to_string(start) +
          ", the file has " + std::to_string(text.size()) + ")",
        array->Line };
    }
  }
  else if (start > text.size() || values > static_cast<long long>(text.size() - start + 1) / 2)
  {
    throw DxError{ "the file is too short for " + std::to_string(values) + " ASCII values",
      array->Line };
  }

  // Read in the file's order (last index fastest), store in VTK's (x fastest).
  vtkSmartPointer<vtkDataArray> out;
  out.TakeReference(vtkDataArray::CreateDataArray(array->VtkType));
  out->SetName(fieldName.c_str());
  out->SetNumberOfComponents(array->Components);
  out->SetNumberOfTuples(static_cast<vtkIdType>(array->Items));
  long long n[3] = { 1, 1, 1 };     // per DX axis: items along it
  int vtkDims[3] = { 1, 1, 1 };     // per world axis
  for (std::size_t p = 0; p < dims; ++p)
  {
    n[p] = grid.CellData ? std::max(1LL, positions->Counts[p] - 1) : positions->Counts[p];
    vtkDims[axis[p]] = static_cast<int>(n[p]);
  }
  double lo, hi;
  TypeRange(array->VtkType, lo, hi);
  const bool integral = array->VtkType != VTK_FLOAT && array->VtkType != VTK_DOUBLE;
  Lexer valueLex(text);
  valueLex.Pos = start;
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(text.data()) + start;
  long long index[3] = { 0, 0, 0 };
  std::string token;
  for (long long item = 0; item < array->Items; ++item)
  {
    long long ijk[3] = { 0, 0, 0 };
    for (std::size_t p = 0; p < dims; ++p)
    {
      ijk[axis[p]] = reversed[p] ? n[p] - 1 - index[p] : index[p];
    }
    const vtkIdType tuple = static_cast<vtkIdType>(ijk[0] + vtkDims[0] * (ijk[1] + vtkDims[1] * ijk[2]));
    for (int c = 0; c < array->Components; ++c)
    {
      double v;
      if (array->Binary)
      {
        v = BinaryValue(*array, bytes);
        bytes += array->TypeSize;
      }
      else
      {
        if (!valueLex.Next(token))
        {
          throw DxError{ "the file ends inside the data (" + std::to_string(item) + " of " +
              std::to_string(array->Items) + " items read)",
            valueLex.Line };
        }
        if (!ParseDouble(token, v) || v < lo || v > hi || (integral && v != std::floor(v)))
        {
          throw DxError{ "value " + std::to_string(item * array->Components + c + 1) + " ('" +
              token + "') is not a finite number of the array's type",
            valueLex.TokenLine };
        }
      }
      out->SetComponent(tuple, c, v);
    }
    // Next DX index: the last axis fastest.
    for (int p = static_cast<int>(dims) - 1; p >= 0; --p)
    {
      if (++index[p] < n[p])
      {
        break;
      }
      index[p] = 0;
    }
  }
  grid.Values = out;
}

DxGrid ReadGrid(const std::string& text, const std::string& wanted)
{
  const DxFile file = ParseHeader(text);
  const DxSelection selection = SelectField(file, wanted);
  DxGrid grid;
  int axis[3] = { -1, -1, -1 };
  bool reversed[3] = { false, false, false };
  long long points = 0, cells = 0;
  PlaceOnAxes(selection.Positions, axis, reversed, points, cells, grid);
  ReadValues(text, file, selection, axis, reversed, points, cells, grid);
  return grid;
}
}


/// The grid of the last RequestInformation.
struct vtkOpenDXReader::Grid : DxGrid
{
};

vtkOpenDXReader::vtkOpenDXReader()
{
  this->SetNumberOfInputPorts(0);
  this->SetNumberOfOutputPorts(1);
}

vtkOpenDXReader::~vtkOpenDXReader()
{
  this->SetFileName(nullptr);
  this->SetFieldName(nullptr);
}

void vtkOpenDXReader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
  os << indent << "FieldName: " << (this->FieldName ? this->FieldName : "(first)") << "\n";
}

int vtkOpenDXReader::CanReadFile(const char* fileName)
{
  if (!fileName)
  {
    return 0;
  }
  std::ifstream in(fileName, std::ios::binary);
  if (!in)
  {
    return 0;
  }
  std::string head(65536, '\0');
  in.read(&head[0], static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  Lexer lex(head);
  std::string token;
  try
  {
    return lex.Next(token) && token == "object" ? 1 : 0;
  }
  catch (const DxError&)
  {
    return 0;
  }
}

int vtkOpenDXReader::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  this->Result.reset();
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  const int empty[6] = { 0, -1, 0, -1, 0, -1 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), empty, 6);
  if (!this->FileName || !*this->FileName)
  {
    vtkErrorMacro("No FileName set.");
    return 1;
  }
  std::ifstream in(this->FileName, std::ios::binary);
  if (!in)
  {
    vtkErrorMacro("Cannot open " << this->FileName << ".");
    return 1;
  }
  std::ostringstream contents;
  contents << in.rdbuf();
  const std::string text = contents.str();

  auto grid = std::make_unique<Grid>();
  try
  {
    static_cast<DxGrid&>(*grid) = ReadGrid(text, this->FieldName ? this->FieldName : "");
  }
  catch (const DxError& e)
  {
    vtkErrorMacro("" << this->FileName << ", line " << e.Line << ": " << e.Message << ".");
    return 1;
  }

  const int extent[6] = { 0, grid->Dimensions[0] - 1, 0, grid->Dimensions[1] - 1, 0,
    grid->Dimensions[2] - 1 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent, 6);
  outInfo->Set(vtkDataObject::SPACING(), grid->Spacing, 3);
  outInfo->Set(vtkDataObject::ORIGIN(), grid->Origin, 3);
  vtkDataObject::SetPointDataActiveScalarInfo(
    outInfo, grid->Values->GetDataType(), grid->Values->GetNumberOfComponents());
  this->Result = std::move(grid);
  return 1;
}

int vtkOpenDXReader::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkImageData* output = vtkImageData::GetData(outputVector, 0);
  output->Initialize();
  if (!this->Result)
  {
    return 1; // the error was reported by RequestInformation; the output stays empty
  }
  const Grid& g = *this->Result;
  output->SetDimensions(g.Dimensions);
  output->SetSpacing(g.Spacing);
  output->SetOrigin(g.Origin);
  if (g.CellData)
  {
    output->GetCellData()->SetScalars(g.Values);
  }
  else
  {
    output->GetPointData()->SetScalars(g.Values);
  }
  return 1;
}
