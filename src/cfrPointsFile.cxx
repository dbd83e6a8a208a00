/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPointsFile.h"

#include "cfrFileUtilities.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

namespace cfr
{
namespace
{
std::string
Trim(const std::string & s)
{
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos)
  {
    return {};
  }
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string
Lower(std::string s)
{
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::vector<std::string>
SplitCsv(const std::string & line)
{
  std::vector<std::string> cells;
  std::string              cell;
  bool                     quoted = false;
  for (char c : line)
  {
    if (c == '"')
    {
      quoted = !quoted;
    }
    else if (c == ',' && !quoted)
    {
      cells.push_back(Trim(cell));
      cell.clear();
    }
    else
    {
      cell += c;
    }
  }
  cells.push_back(Trim(cell));
  return cells;
}

// Coordinates (mm) and areas (mm²) beyond a kilometre are no scanner's: refusing them keeps every
// sum and product the solvers form finite.
constexpr double               CoordinateLimit = 1e6;
constexpr double               WeightLimit = 1e6;
const std::vector<std::string> KnownColumns = {
  "slice", "x", "y", "z", "fiducial", "nx", "ny", "nz", "weight", "area"
};

// Throws PointsFileError naming the source and the line (0: the whole file).
struct Failure
{
  const std::string & source;

  [[noreturn]] void
  operator()(int line, const std::string & what) const
  {
    throw PointsFileError(source + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what);
  }
};

struct Header
{
  std::map<std::string, std::size_t> column; // lower-case name -> position
  bool                               hasLabels = false;
  bool                               hasNormals = false;
};

struct Row
{
  int           line = 0;
  ObservedPoint point;
  Vector3       normal = Vector3::Zero(); // unit, when the file gives normals
};

Header
ParseHeader(const std::vector<std::string> & cells, int line, const Failure & fail)
{
  Header header;
  for (std::size_t i = 0; i < cells.size(); ++i)
  {
    const std::string name = Lower(cells[i]);
    if (std::find(KnownColumns.begin(), KnownColumns.end(), name) == KnownColumns.end())
    {
      fail(line,
           "unknown column \"" + cells[i] +
             "\"; the columns are slice,x,y,z and optionally fiducial, nx,ny,nz, weight, area");
    }
    if (header.column.count(name))
    {
      fail(line, "column \"" + name + "\" appears twice");
    }
    header.column[name] = i;
  }
  for (const char * required : { "slice", "x", "y", "z" })
  {
    if (!header.column.count(required))
    {
      fail(line,
           std::string("the header has no \"") + required +
             "\" column; the first line must name the columns, e.g. slice,x,y,z");
    }
  }
  const auto normals = header.column.count("nx") + header.column.count("ny") + header.column.count("nz");
  if (normals != 0 && normals != 3)
  {
    fail(line, "give all three of nx,ny,nz or none");
  }
  header.hasNormals = normals == 3;
  header.hasLabels = header.column.count("fiducial") > 0;
  return header;
}

// A finite number (an underflow to zero is its value); with a limit, at most that in magnitude.
double
ParseNumber(const std::string & name, const std::string & cell, double limit, const char * unit, int line,
            const Failure & fail)
{
  char * end = nullptr;
  errno = 0;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || *end != '\0' || std::isnan(v))
  {
    fail(line, name + " = \"" + cell + "\" is not a number");
  }
  if (std::isinf(v))
  {
    fail(line,
         name + " = \"" + cell +
           "\" is out of range: " + (errno == ERANGE ? "it overflows a double" : "an infinity is not a measurement"));
  }
  if (limit > 0 && std::abs(v) > limit)
  {
    std::ostringstream what;
    what << name << " = \"" << cell << "\" is out of range: it must lie within ±" << limit << unit;
    fail(line, what.str());
  }
  return v;
}

int
ParseLabel(const std::string & name, const FiducialPattern & pattern, int line, const Failure & fail)
{
  if (name.empty() || name == "?")
  {
    return -1;
  }
  const int label = pattern.IndexOf(name);
  if (label < 0)
  {
    std::string names;
    for (const Fiducial & f : pattern.GetFiducials())
    {
      names += (names.empty() ? "" : ", ") + f.name;
    }
    fail(line,
         "fiducial \"" + name + "\" is not in pattern \"" + pattern.GetName() + "\" (" + names +
           "); leave it empty when unknown");
  }
  return label;
}

Row
ParseRow(const std::vector<std::string> & cells, const Header & header, const FiducialPattern & pattern, int line,
         const Failure & fail)
{
  const auto number = [&](const std::string & name, double limit, const char * unit) {
    return ParseNumber(name, cells[header.column.at(name)], limit, unit, line, fail);
  };
  Row row;
  row.line = line;
  row.point.position = { number("x", CoordinateLimit, " mm"),
                         number("y", CoordinateLimit, " mm"),
                         number("z", CoordinateLimit, " mm") };
  if (header.column.count("weight"))
  {
    row.point.weight = number("weight", WeightLimit, "");
    if (!(row.point.weight > 0))
    {
      fail(line, "weight must be positive");
    }
  }
  if (header.column.count("area"))
  {
    row.point.area = number("area", CoordinateLimit, " mm²");
  }
  if (header.hasLabels)
  {
    row.point.label = ParseLabel(cells[header.column.at("fiducial")], pattern, line, fail);
  }
  if (header.hasNormals)
  {
    // Only the direction matters: any finite size, normalised without overflow.
    const Vector3 n(number("nx", 0, ""), number("ny", 0, ""), number("nz", 0, ""));
    if (n.cwiseAbs().maxCoeff() == 0)
    {
      fail(line, "the normal nx,ny,nz is zero");
    }
    row.normal = UnitVector(n);
  }
  return row;
}

// The normal the rows give (all the same), or the one fitted to their points.
Vector3
SliceNormal(const std::string & id, const std::vector<Row> & rows, const Vector3 & centroid, bool given,
            const Failure & fail)
{
  if (given)
  {
    const Vector3 normal = rows.front().normal;
    for (const Row & row : rows)
    {
      if (std::abs(std::abs(row.normal.dot(normal)) - 1) > 1e-6)
      {
        fail(row.line, "slice \"" + id + "\" has two different normals; one slice id is one image plane");
      }
    }
    return normal;
  }
  if (rows.size() < 3)
  {
    fail(rows.front().line,
         "slice \"" + id + "\" has " + std::to_string(rows.size()) +
           " point(s): its plane needs 3 non-collinear points, or give nx,ny,nz");
  }
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Row & row : rows)
  {
    const Vector3 d = row.point.position - centroid;
    scatter += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  // Collinear points leave the plane free to turn about their line.
  if (eig.eigenvalues()(1) < 1e-6 * std::max(1.0, eig.eigenvalues()(2)))
  {
    fail(rows.front().line, "the points of slice \"" + id + "\" are collinear: their plane is unknown; give nx,ny,nz");
  }
  Vector3 normal = eig.eigenvectors().col(0);
  // A fixed sign for the fitted normal, so the same points always give the same plane.
  Eigen::Index k;
  normal.cwiseAbs().maxCoeff(&k);
  return normal(k) < 0 ? Vector3(-normal) : normal;
}

SliceObservation
BuildSlice(const std::string & id, const std::vector<Row> & rows, bool normalsGiven, double planeTolerance,
           const Failure & fail)
{
  Vector3 centroid = Vector3::Zero();
  for (const Row & row : rows)
  {
    centroid += row.point.position;
  }
  centroid /= static_cast<double>(rows.size());
  const Vector3    normal = SliceNormal(id, rows, centroid, normalsGiven, fail);
  SliceObservation slice;
  slice.plane = ImagePlane::FromNormal(centroid, normal);
  for (const Row & row : rows)
  {
    const double off = std::abs((row.point.position - centroid).dot(normal));
    if (off > planeTolerance)
    {
      std::ostringstream what;
      what << "point " << std::fixed << std::setprecision(2) << off << " mm off the plane of slice \"" << id
           << "\" (tolerance " << planeTolerance << " mm); a slice id must name one image plane";
      fail(row.line, what.str());
    }
    slice.points.push_back(row.point);
  }
  return slice;
}
} // namespace

PointsFile
ParsePointsFile(const std::string & csvText, const std::string & source, const FiducialPattern & pattern,
                double planeTolerance)
{
  const Failure     fail{ source };
  std::string       text = csvText;
  const std::string problem = PrepareTextInput(text);
  if (!problem.empty())
  {
    fail(0, problem);
  }
  std::istringstream                      in(text);
  std::string                             line;
  int                                     lineNumber = 0;
  bool                                    headerRead = false;
  Header                                  header;
  std::vector<std::string>                order; // slice ids in order of first appearance
  std::map<std::string, std::vector<Row>> rows;
  while (std::getline(in, line))
  {
    ++lineNumber;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#')
    {
      continue;
    }
    const std::vector<std::string> cells = SplitCsv(trimmed);
    if (!headerRead)
    {
      header = ParseHeader(cells, lineNumber, fail);
      headerRead = true;
      continue;
    }
    if (cells.size() != header.column.size())
    {
      fail(lineNumber,
           "has " + std::to_string(cells.size()) + " fields, the header " + std::to_string(header.column.size()));
    }
    const std::string & id = cells[header.column.at("slice")];
    if (id.empty())
    {
      fail(lineNumber, "the slice id is empty");
    }
    const Row row = ParseRow(cells, header, pattern, lineNumber, fail);
    if (!rows.count(id))
    {
      order.push_back(id);
    }
    rows[id].push_back(row);
  }
  if (!headerRead)
  {
    fail(0, "is empty; expected a header slice,x,y,z and one line per point");
  }
  if (order.empty())
  {
    fail(0, "has a header but no points");
  }
  PointsFile result;
  result.hasLabels = header.hasLabels;
  result.hasNormals = header.hasNormals;
  for (const std::string & id : order)
  {
    result.sliceIds.push_back(id);
    result.slices.push_back(BuildSlice(id, rows[id], header.hasNormals, planeTolerance, fail));
  }
  return result;
}

PointsFile
ReadPointsFile(const std::string & path, const FiducialPattern & pattern, double planeTolerance)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
  {
    throw PointsFileError(path + ": cannot open the points file (" + std::strerror(errno) + "); check the path");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return ParsePointsFile(text.str(), path, pattern, planeTolerance);
}

namespace
{
// A cell as ParsePointsFile reads it back: quoted when it holds a comma or would start a comment.
std::string
CsvCell(const std::string & text)
{
  return text.find(',') != std::string::npos || (!text.empty() && text[0] == '#') ? '"' + text + '"' : text;
}
} // namespace

std::string
PointsFileToCsv(const std::vector<SliceObservation> & slices, const FiducialPattern & pattern,
                const std::vector<std::string> & sliceIds)
{
  std::ostringstream out;
  out << std::setprecision(17);
  out << "slice,x,y,z,fiducial,nx,ny,nz\n";
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    const std::string id = CsvCell(k < sliceIds.size() ? sliceIds[k] : std::to_string(k));
    const Vector3     n = slices[k].plane.Normal();
    for (const ObservedPoint & p : slices[k].points)
    {
      const bool labelled = p.label >= 0 && p.label < static_cast<int>(pattern.size());
      out << id << ',' << p.position.x() << ',' << p.position.y() << ',' << p.position.z() << ','
          << (labelled ? CsvCell(pattern.GetFiducials()[p.label].name) : std::string()) << ',' << n.x() << ',' << n.y()
          << ',' << n.z() << '\n';
    }
  }
  return out.str();
}

void
WritePointsFile(const std::vector<SliceObservation> & slices, const FiducialPattern & pattern, const std::string & path,
                const std::vector<std::string> & sliceIds)
{
  WriteFileAtomically(path, PointsFileToCsv(slices, pattern, sliceIds));
}

} // namespace cfr
