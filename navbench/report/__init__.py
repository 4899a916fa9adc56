"""What is read back from run folders: aggregation (results), the tables of the paper and of
consistency (table_lines, tables, ensemble_tables), the figures, and paired comparisons (compare).
"""
