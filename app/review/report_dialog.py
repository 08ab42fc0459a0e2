"""Study results in the app: the Table 2 grid, the bar plot, agreement, problems; save HTML and CSV."""

from __future__ import annotations

from PySide6.QtCore import QByteArray
from PySide6.QtGui import QPainter, QPixmap
from PySide6.QtSvg import QSvgRenderer
from PySide6.QtWidgets import (QDialog, QDialogButtonBox, QFileDialog, QLabel, QTableWidget,
                               QTableWidgetItem, QVBoxLayout)

from core.io.atomic import write_text_atomic
from core.review.report import bars_svg, csv_text, html_report
from core.review.stats import CONDITION_ROWS


def _pct(r) -> str:
    if r is None or r.get("rate") is None:
        return "-"
    return f"{100 * r['rate']:.1f}%  [{100 * r['ci_low']:.0f}-{100 * r['ci_high']:.0f}]  n={r['n']}"


def svg_pixmap(svg: str) -> QPixmap:
    """The SVG text drawn at its own size (QtSvg only: QtSvgWidgets is not in the frozen app)."""
    r = QSvgRenderer(QByteArray(svg.encode("utf-8")))
    pm = QPixmap(r.defaultSize())
    pm.fill()
    with QPainter(pm) as p:
        r.render(p)
    return pm


class ReportDialog(QDialog):
    """Shows the dict of :func:`core.review.stats.summarise`."""

    def __init__(self, result: dict, parent=None):
        super().__init__(parent)
        self.result = result
        s = result["study"]
        self.setWindowTitle(f"Study results - {s['name'] or s['id']}")
        rz = result.get("recognizer") or {}
        rows = [(label, c, False) for c, label in CONDITION_ROWS]
        if rz:
            rows += [(f"recognizer, {label.split(' ')[0]}", c, True) for c, label in CONDITION_ROWS]
        self.table = QTableWidget(len(rows), len(result["targets"]), self, objectName="resultTable")
        self.table.setHorizontalHeaderLabels([t["name"] for t in result["targets"]])
        self.table.setVerticalHeaderLabels([r[0] for r in rows])
        for i, (_label, c, auto) in enumerate(rows):
            for j, t in enumerate(result["targets"]):
                v = (rz["targets"].get(t["name"], {}).get(c)) if auto else None
                text = (f"{100 * v:.1f}%" if v is not None else "-") if auto else _pct(t[c])
                self.table.setItem(i, j, QTableWidgetItem(text))
        self.table.resizeColumnsToContents()
        self.table.setFixedHeight(self.table.horizontalHeader().height() + self.table.verticalHeader().length() + 4)
        self.plot = QLabel(self, objectName="resultPlot")
        self.plot.setPixmap(svg_pixmap(bars_svg(result)))
        ag = result["agreement"]
        kappa = f"{ag['kappa']:.3f}" if ag["kappa"] is not None else f"n/a ({ag['note']})"
        self.info = QLabel(f"{result['answers']} answers from {len(result['reviewers'])} reviewers "
                           f"({', '.join(result['reviewers'])}). Fleiss' kappa {kappa} over {ag['subjects']} "
                           "trials. 95% Wilson intervals.", self, objectName="resultInfo")
        self.info.setWordWrap(True)
        # remote (the exported web page) and desktop answers apart; both are counted above alike
        self.sources = QLabel("Answers by source: " + "; ".join(
            f"{s['source']} {_pct(s['all'])} ({len(s['reviewers'])} reviewers)" for s in result.get("sources") or [])
            or "", self, objectName="resultSources")
        self.sources.setWordWrap(True)
        self.problems = QLabel("<br>".join(result["problems"]) or "No problems reading the sessions.", self,
                               objectName="resultProblems")
        self.problems.setWordWrap(True)
        buttons = QDialogButtonBox(QDialogButtonBox.Close, parent=self)
        self.save_html = buttons.addButton("Save &HTML report...", QDialogButtonBox.ActionRole)
        self.save_csv = buttons.addButton("Save &CSV...", QDialogButtonBox.ActionRole)
        self.save_html.clicked.connect(lambda: self._save("HTML report (*.html)", html_report))
        self.save_csv.clicked.connect(lambda: self._save("CSV (*.csv)", csv_text))
        buttons.rejected.connect(self.reject)
        lay = QVBoxLayout(self)
        for w in (self.table, self.plot, self.info, self.sources, self.problems, buttons):
            lay.addWidget(w)
        self.resize(max(640, self.table.horizontalHeader().length() + 240), 560)

    def write(self, path, make) -> None:
        write_text_atomic(path, make(self.result))

    def _save(self, filt, make):
        p, _ = QFileDialog.getSaveFileName(self, "Save", "", filt)
        if p:
            try:
                self.write(p, make)
            except OSError as e:
                self.problems.setText(f"Not saved: {e.strerror or e}")
