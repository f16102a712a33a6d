"""Problems found in the inputs, each naming the file, line and column, and what was done about it.

Nothing is silently dropped: every row or file left out of a computation is an Issue, and the reports
print the list ("what was left out").
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Optional

LEFT_OUT = "left out"
KEPT = "kept"


@dataclass(frozen=True)
class Issue:
    file: str
    line: Optional[int]      # 1-based line of the file (the header is line 1); None for the whole file
    column: Optional[str]    # column name (or index) the problem is in; None for the whole row or file
    message: str          # what was wrong and what to do next
    action: str = LEFT_OUT  # LEFT_OUT or KEPT (kept with a note, e.g. a duplicate merged)

    def __str__(self):
        where = self.file
        if self.line is not None:
            where += f":{self.line}"
        if self.column is not None:
            where += f" column '{self.column}'"
        return f"{where}: {self.message} [{self.action}]"

    def as_dict(self):
        return asdict(self)


class InputError(ValueError):
    """An input that cannot be used at all (e.g. a missing file, or in strict mode any issue)."""

    def __init__(self, issue):
        super().__init__(str(issue))
        self.issue = issue


class IssueLog:
    """Collects the issues of one assessment, in the order found."""

    def __init__(self):
        self.issues = []

    def add(self, file, line, column, message, action=LEFT_OUT):
        issue = Issue(str(file), line, column, message, action)
        self.issues.append(issue)
        return issue

    def extend(self, issues):
        self.issues.extend(issues)

    def left_out(self):
        return [i for i in self.issues if i.action == LEFT_OUT]

    def __len__(self):
        return len(self.issues)

    def __iter__(self):
        return iter(self.issues)
