// tests for codesign lqr
