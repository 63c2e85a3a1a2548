"""The HTML report as Chromium renders it: the page Chromium dumped (--dump-dom, after its
scripts ran) must say it is ready, hold no script error, have drawn plots that are not blank, and
show the numbers of keyfit's JSON report for the same run.

  python3 html_check.py DUMPED.html REPORT.json
"""
import json
import re
import sys

dom = open(sys.argv[1], encoding="utf-8").read()
report = json.load(open(sys.argv[2]))["files"][0]
failures = []
body = re.search(r"<body([^>]*)>", dom)
attrs = body.group(1) if body else ""
if 'data-ready="1"' not in attrs:
    failures.append("the page never became ready")
if "data-error" in attrs:
    failures.append("a script threw: " + re.search(r'data-error="([^"]*)"', attrs).group(1))
inks = [int(x) for x in re.findall(r'data-ink="(\d+)"', dom)]
if not inks or max(inks) < 2000:
    failures.append(f"no plot drawn with ink ({inks[:5]})")
totals = report["totals"]
n = len(report["channels"])
if f"{n} of {n} channels" not in dom:
    failures.append(f"the page does not count {n} channels")
if f"<td>{totals['keys']} (" not in dom:
    failures.append(f"the page does not say {totals['keys']} keys")
if "lower_bound_spans" in totals and f"lower bound of {totals['lower_bound_spans']} " not in dom:
    failures.append(f"the page does not say the lower bound {totals['lower_bound_spans']}")
cards = dom.count('class="card"')
load = re.search(r'data-loadms="(\d+)"', attrs)
zoom = re.search(r'data-zoomms="([0-9.]+)"', attrs)
print(f"chromium: ready, {cards} channel cards, {len(inks)} plots drawn (most ink {max(inks or [0])} "
      f"pixels), {totals['keys']} keys and {n} channels as the JSON report says; loaded in "
      f"{load.group(1) if load else '?'} ms, a zoom redrawn in {zoom.group(1) if zoom else '?'} ms")
for f in failures:
    print("FAIL " + f)
sys.exit(1 if failures else 0)
