#include <fmt/format.h>
#include <warpcheck/validate/report/number_text.h>
#include <warpcheck/validate/report/report_pages.h>
#include <warpcheck/validate/report/table3_columns.h>

namespace warpcheck::report {

namespace {

std::string mdEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|' || c == '\\' || c == '*' || c == '_' || c == '`') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out;
}

}  // namespace

std::string summaryMarkdown(const ResultsData& r, const std::string& resultsDir,
                            const std::vector<SequenceOutput>& outs, DataCopies data) {
  std::string md = "# warpcheck report\n\n";
  md += fmt::format(
      "- warpcheck version: {}\n- git commit: {}\n- machine: {}\n- date (UTC): {}\n"
      "- command: `{}`\n- results directory: `{}`\n\n",
      mdEscape(r.warpcheckVersion), mdEscape(r.gitCommit), mdEscape(r.machine), mdEscape(r.date),
      r.command, resultsDir);
  md +=
      "## Summary (the paper's Table 3)\n\n"
      "Max per-frame mean endpoint error over the `all` set (px); gains over the depth-image "
      "warp (×). Paper values beside ours.\n\n";
  std::vector<Table3Row> rows;
  for (const SequenceOutput& o : outs) rows.push_back(table3Row(*o.data));
  const std::vector<const Table3Column*> shown = shownTable3Columns(rows);
  md += "| sequence |";
  for (const Table3Column* c : shown) md += fmt::format(" {} |", c->label);
  md += "\n|---|";
  for (size_t i = 0; i < shown.size(); ++i) md += "---|";
  md += "\n";
  for (size_t i = 0; i < outs.size(); ++i) {
    md += fmt::format("| [{}](#seq-{}) |", mdEscape(rows[i].motion), outs[i].id);
    for (const Table3Column* c : shown) md += fmt::format(" {} |", table3CellText(*c, rows[i]));
    md += "\n";
  }
  md +=
      "\n![max error per sequence](plots/dof_error.svg)\n\n![gain per "
      "sequence](plots/dof_gain.svg)\n";
  for (const SequenceOutput& o : outs) {
    const SequenceData& s = *o.data;
    md += fmt::format(
        "\n<a id=\"seq-{}\"></a>\n## {}\n\n{}; {} frames, {} refreshes.\n\n![{} "
        "per-frame error]({})\n",
        o.id, mdEscape(s.name), refreshText(s), s.frames, o.refreshMarkers, mdEscape(s.name),
        o.plotFile);
    if (!o.hasWorstFrame) {
      for (const std::string& n : o.notes) md += fmt::format("\n{}\n", mdEscape(n));
      continue;
    }
    md += fmt::format("\nWorst frame {} (base {}): mean |lf − gt| {} px.\n\n", o.worstFrame,
                      o.worstBase, pixelText(o.error.meanPx));
    for (const auto& [label, file] :
         std::vector<std::pair<const char*, std::string>>{{"error heatmap", o.errorPng},
                                                          {"ground-truth flow", o.gtFlowPng},
                                                          {"linearized flow", o.lfFlowPng},
                                                          {"base image", o.basePng},
                                                          {"splatted image", o.splatPng},
                                                          {"ray-traced frame", o.framePng},
                                                          {"hole mask", o.holesPng}}) {
      if (!file.empty()) md += fmt::format("- [{}]({})\n", label, file);
    }
  }
  md += "\n## Data\n\n- [results.json](data/results.json)\n";
  if (data.frames) md += "- [frames.csv](data/frames.csv)\n";
  if (data.table3) md += "- [table3.csv](data/table3.csv)\n";
  md += "- [index.html](index.html) (the full report with every plot inline)\n";
  md += fmt::format("\n## Conventions\n\n```\n{}\n```\n", r.conventions);
  return md;
}

}  // namespace warpcheck::report
