// tests for codesign fit
