"""The paper study: its runs, its printed tables, its claims, its report and figures."""
